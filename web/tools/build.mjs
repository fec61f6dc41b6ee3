// npm run build: bundle src/ into dist/ (index.html, app.js, app.css with
// uPlot's css). No CDN, nothing fetched at run time.
import * as esbuild from "esbuild";
import { mkdir, copyFile, rm, stat } from "node:fs/promises";
import { fileURLToPath } from "node:url";
import path from "node:path";

const root = path.dirname(path.dirname(fileURLToPath(import.meta.url)));
const src = path.join(root, "src");
const dist = path.join(root, "dist");
const watch = process.argv.includes("--watch");

await rm(dist, { recursive: true, force: true });
await mkdir(dist, { recursive: true });
await copyFile(path.join(src, "index.html"), path.join(dist, "index.html"));

const options = {
  entryPoints: { app: path.join(src, "main.js") },
  bundle: true,
  format: "esm",
  target: ["es2022"],
  minify: !watch,
  sourcemap: watch ? "inline" : false,
  outdir: dist,
  legalComments: "eof",
  logLevel: "info",
};
const cssOptions = {
  entryPoints: { app: path.join(src, "app.css") },
  bundle: true,
  minify: !watch,
  outdir: dist,
  logLevel: "info",
};

if (watch) {
  const a = await esbuild.context(options);
  const b = await esbuild.context(cssOptions);
  await Promise.all([a.watch(), b.watch()]);
  console.log("watching src/ (index.html is copied once)");
} else {
  await esbuild.build(options);
  await esbuild.build(cssOptions);
  for (const f of ["index.html", "app.js", "app.css"]) {
    const s = await stat(path.join(dist, f));
    console.log(`dist/${f}  ${(s.size / 1024).toFixed(1)} KiB`);
  }
}
