// deformd's log (spdlog underneath): one line per event on stdout, each opening with its UTC
// time and level ("2026-12-21T23:19:09.123456Z info deformd: map version 3 accepted ...").
#pragma once

#include <memory>
#include <mutex>
#include <ostream>
#include <streambuf>
#include <string>

#include "deformd/service/config.h"

namespace deformd::service {

/// Makes deformd's log the process's default spdlog logger, showing `level` and above. Call once,
/// before the threads that log start.
void SetUpLog(LogLevel level = LogLevel::kInfo);

/// Writes one line at `level` (no trailing newline needed). Thread-safe.
void Log(LogLevel level, const std::string& line);

/// An ostream whose every line becomes one log line, for code that reports on a stream: at
/// warning level when the line opens "deformd: warning: " (that word is dropped, the level says
/// it), at error level for "deformd: error: ", else at info. Thread-safe per line.
class LogStream : public std::ostream {
 public:
  LogStream();
  ~LogStream() override;
  LogStream(const LogStream&) = delete;
  LogStream& operator=(const LogStream&) = delete;

 private:
  class Buffer : public std::streambuf {
   public:
    ~Buffer() override;

   protected:
    int_type overflow(int_type c) override;
    std::streamsize xsputn(const char* s, std::streamsize n) override;

   private:
    void Emit();
    std::mutex mutex_;
    std::string line_;
  };
  Buffer buffer_;
};

}  // namespace deformd::service
