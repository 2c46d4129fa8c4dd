#include "plot_script.hpp"

#include <cstdio>
#include <cstdlib>

namespace xvert::batch {

void RunPlotScript(const std::string& root, const std::string& out_dir, const std::string& script,
                   const std::vector<std::string>& csvs) {
  std::string cmd = "/usr/bin/python3 '" + root + "/scripts/" + script + "' --out '" + out_dir + "'";
  for (const auto& p : csvs) cmd += " '" + p + "'";
  std::fflush(stdout);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) std::fprintf(stderr, "xvert_batch: plotting failed (exit %d); the CSV files are complete\n", rc);
}

}  // namespace xvert::batch
