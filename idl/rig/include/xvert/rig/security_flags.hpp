// The DDS Security flags of every program that joins a rig, in one place:
// --no-security and --security-dir, for DdsOverrides (rig_config.hpp).
// Header-only, for the programs' command lines (CLI11, which each of them
// links); the rig library itself does not use it.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace xvert::rig {

inline void AddSecurityFlags(CLI::App& app, bool* no_security, std::string* security_dir) {
  app.add_flag("--no-security", *no_security,
               "no DDS Security: no credentials (interop, benchmarks); a secure rig then exchanges nothing with "
               "this process");
  app.add_option("--security-dir", *security_dir,
                 "DDS Security files (CA, identities, permissions; default: $XVERT_SECURITY_DIR, else the rig's)");
}

}  // namespace xvert::rig
