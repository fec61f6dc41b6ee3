# Generators of the documentation derived from the code. `config_doc` writes
# docs/config.md from the schema (./dev docs runs it); the tests only compare.
add_executable(diffctl_config_doc render_config_doc.cc)
target_link_libraries(diffctl_config_doc PRIVATE diffctl_config)
add_custom_target(config_doc
  COMMAND diffctl_config_doc ${PROJECT_SOURCE_DIR}/docs/config.md
  COMMENT "Writing docs/config.md from the schema (config/schema.cc)"
  VERBATIM)
