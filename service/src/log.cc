#include "deformd/service/log.h"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

namespace deformd::service {
namespace {

spdlog::level::level_enum ToSpdlog(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return spdlog::level::debug;
    case LogLevel::kInfo:
      return spdlog::level::info;
    case LogLevel::kWarning:
      return spdlog::level::warn;
    case LogLevel::kError:
      return spdlog::level::err;
  }
  return spdlog::level::info;
}

// The level a line written on a LogStream is at, and the line without the word that said it.
LogLevel LevelOf(std::string* line) {
  static const std::string kPrefix = "deformd: ";
  for (const auto& [word, level] :
       {std::pair<std::string, LogLevel>{"warning: ", LogLevel::kWarning},
        std::pair<std::string, LogLevel>{"error: ", LogLevel::kError}}) {
    if (line->compare(0, kPrefix.size() + word.size(), kPrefix + word) == 0) {
      line->erase(kPrefix.size(), word.size());
      return level;
    }
  }
  return LogLevel::kInfo;
}

}  // namespace

void SetUpLog(LogLevel level) {
  auto sink = std::make_shared<spdlog::sinks::stdout_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>("deformd", std::move(sink));
  // UTC with microseconds, then the level in full ("info", "warning", "error").
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%fZ %l %v", spdlog::pattern_time_type::utc);
  logger->set_level(ToSpdlog(level));
  logger->flush_on(spdlog::level::trace);  // every line, so a watcher of the file sees it at once.
  spdlog::set_default_logger(std::move(logger));
}

void Log(LogLevel level, const std::string& line) {
  spdlog::default_logger_raw()->log(ToSpdlog(level), "{}", line);
}

LogStream::LogStream() : std::ostream(nullptr) { rdbuf(&buffer_); }

LogStream::~LogStream() { flush(); }

LogStream::Buffer::~Buffer() {
  if (!line_.empty()) Emit();
}

LogStream::Buffer::int_type LogStream::Buffer::overflow(int_type c) {
  if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
  std::lock_guard<std::mutex> lock(mutex_);
  if (traits_type::to_char_type(c) == '\n') {
    Emit();
  } else {
    line_.push_back(traits_type::to_char_type(c));
  }
  return c;
}

std::streamsize LogStream::Buffer::xsputn(const char* s, std::streamsize n) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::streamsize i = 0; i < n; ++i) {
    if (s[i] == '\n') {
      Emit();
    } else {
      line_.push_back(s[i]);
    }
  }
  return n;
}

void LogStream::Buffer::Emit() {
  std::string line = std::move(line_);
  line_.clear();
  const LogLevel level = LevelOf(&line);
  Log(level, line);
}

}  // namespace deformd::service
