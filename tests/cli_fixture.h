// The command-line tests' fixture: a fresh directory per test, and runs of the wellspaced tool
// (WELLSPACED_CLI) with their exit code, stdout and stderr.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "temp_dir.h"

namespace wellspaced::test {

struct Outcome {
  int code = -1;
  std::string out, err;
};

class Cli : public TempDirTest {
 protected:

  Outcome run(const std::string& args) {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd =
        std::string(WELLSPACED_CLI) + " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    Outcome o;
    o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = readFile(out);
    o.err = readFile(err);
    fs::remove(out);
    fs::remove(err);
    return o;
  }
  std::string example(const char* name) { return std::string(WELLSPACED_SOURCE_DIR) + "/examples/" + name; }
  fs::path write(const char* name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  std::vector<std::string> entries() {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
};

}  // namespace wellspaced::test
