/// @file files.h
/// @brief Internal file helpers of the plugin: file-name extensions and atomic writes.
#pragma once

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "wellspaced/errors.h"

namespace wellspaced {

/// The extension of a file name, lower-cased, without the dot ("" when none).
inline std::string extensionOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

/// The whole content of a file. @throw InputError "PATH: cannot read the file (reason)"
inline std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read the file (" + std::strerror(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read the file (" + std::strerror(errno) + ")");
  return text.str();
}

/// A file written under a temporary name beside its destination and renamed on commit(); a file
/// never committed is removed. Formatted text (print) is buffered.
class AtomicFile {
 public:
  /// @throw InputError if the temporary file cannot be created (message names path)
  explicit AtomicFile(const std::string& path) : path_(path), temp_(path + ".tmp-" + std::to_string(::getpid())) {
    file_ = std::fopen(temp_.c_str(), "wb");
    if (!file_) throw InputError(path_ + ": cannot write the file (" + std::strerror(errno) + ")");
  }
  ~AtomicFile() {
    if (file_) std::fclose(file_);
    if (!committed_) std::remove(temp_.c_str());
  }
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// @throw InputError on a write error
  void write(const void* data, std::size_t bytes) {
    flushText();
    put(data, bytes);
  }
  void write(const std::string& s) { write(s.data(), s.size()); }
  /// Append formatted text (fmt syntax). @throw InputError on a write error
  template <typename... Args>
  void print(fmt::format_string<Args...> format, Args&&... args) {
    fmt::format_to(std::back_inserter(text_), format, std::forward<Args>(args)...);
    if (text_.size() > (1 << 20)) flushText();
  }
  /// Replace bytes already written at offset (from the file's start) and go on at the end.
  /// @throw InputError on a write error
  void overwrite(std::size_t offset, const std::string& bytes) {
    flush();
    writeAt(offset, bytes.data(), bytes.size());
  }
  /// Write bytes at offset (from the file's start) without moving the end of the sequential
  /// writes: safe from several threads at once for disjoint ranges (pwrite). Call flush() after
  /// the sequential writes these follow. @throw InputError on a write error
  void writeAt(std::size_t offset, const void* data, std::size_t bytes) {
    const char* p = static_cast<const char*>(data);
    while (bytes > 0) {
      const ssize_t n = ::pwrite(::fileno(file_), p, bytes, off_t(offset));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) fail();
      p += n;
      offset += std::size_t(n);
      bytes -= std::size_t(n);
    }
  }
  /// Hand what is buffered to the system (before writeAt). @throw InputError
  void flush() {
    flushText();
    if (std::fflush(file_) != 0) fail();
  }
  /// Close the temporary file without renaming it yet (see rename()). @throw InputError
  void close() {
    flushText();
    const bool ok = std::fflush(file_) == 0 && std::fclose(file_) == 0;
    file_ = nullptr;
    if (!ok) fail();
  }
  /// Give the closed file its name. @throw InputError
  void rename() {
    if (std::rename(temp_.c_str(), path_.c_str()) != 0) fail();
    committed_ = true;
  }
  /// close() and rename(). @throw InputError
  void commit() {
    close();
    rename();
  }

 private:
  void put(const void* data, std::size_t bytes) {
    if (bytes && std::fwrite(data, 1, bytes, file_) != bytes) fail();
  }
  void flushText() {
    put(text_.data(), text_.size());
    text_.clear();
  }
  [[noreturn]] void fail() { throw InputError(path_ + ": cannot write the file (" + std::strerror(errno) + ")"); }
  std::string path_, temp_;
  std::FILE* file_ = nullptr;
  fmt::memory_buffer text_;
  bool committed_ = false;
};

}  // namespace wellspaced
