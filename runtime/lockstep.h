// Placeholder, replaced by the lockstep runner.
#pragma once
