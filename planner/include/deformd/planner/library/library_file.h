// Reading and writing whole files safely: a library on disk is either the previous complete file
// or the new complete one, never a half-written mix (DESIGN.md §4).
#pragma once

#include <string>
#include <string_view>

namespace deformd::planner {

// Where a write may be made to stop, so tests can simulate a process that dies mid-write.
enum class WriteFault {
  kNone,
  kStopBeforeRename,  // the temporary file is written and flushed, then left in place unrenamed.
};

// Writes `bytes` to `path` atomically: a temporary file in the same folder, written, fsync'ed,
// renamed over `path`, then the folder fsync'ed so the rename survives a power cut.
// @throws std::runtime_error naming the path and the system's reason when any step fails (the
// temporary file is removed then). With WriteFault::kStopBeforeRename it returns after the flush
// and leaves `path` untouched. A successful write also removes the temporary files of `path`
// that writes which died before their rename left behind, once they are a minute old.
void WriteFileAtomically(const std::string& path, std::string_view bytes,
                         WriteFault fault = WriteFault::kNone);

// Removes every temporary file that a write of `path` left behind when its process was killed
// before the rename, whatever its age: for a start, when no write of `path` can be in progress.
// @returns how many were removed. Best effort: a file that cannot be removed stays.
int RemoveTemporaryFiles(const std::string& path);

// The whole content of `path`. @throws std::runtime_error naming the path and the reason.
std::string ReadWholeFile(const std::string& path);

}  // namespace deformd::planner
