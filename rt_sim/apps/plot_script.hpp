// xvert_batch's figures: a Python script of scripts/ run on CSV files it
// has written, drawing into the output folder. A failure only warns: the
// CSV files are complete either way.
#pragma once

#include <string>
#include <vector>

namespace xvert::batch {

// Runs /usr/bin/python3 ROOT/scripts/SCRIPT --out OUT_DIR CSV... (stdout
// flushed first, so that the script's lines follow ours).
void RunPlotScript(const std::string& root, const std::string& out_dir, const std::string& script,
                   const std::vector<std::string>& csvs);

}  // namespace xvert::batch
