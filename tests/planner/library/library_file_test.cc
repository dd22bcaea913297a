#include "deformd/planner/library/library_file.h"

#include <dirent.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace deformd::planner {
namespace {

// A fresh folder under the system's temporary folder, removed with its files at the end.
class TempFolder {
 public:
  TempFolder() {
    std::string name = (std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp");
    name += "/deformd-file-test-XXXXXX";
    path_ = ::mkdtemp(name.data()) ? name : "";
  }
  ~TempFolder() {
    for (const std::string& f : Files()) ::unlink((path_ + "/" + f).c_str());
    ::rmdir(path_.c_str());
  }
  const std::string& path() const { return path_; }
  std::vector<std::string> Files() const {
    std::vector<std::string> names;
    if (DIR* dir = ::opendir(path_.c_str())) {
      while (dirent* e = ::readdir(dir)) {
        const std::string n = e->d_name;
        if (n != "." && n != "..") names.push_back(n);
      }
      ::closedir(dir);
    }
    return names;
  }

 private:
  std::string path_;
};

TEST(WriteFileAtomicallyTest, WritesAndReplacesTheWholeFile) {
  TempFolder folder;
  const std::string path = folder.path() + "/a.dlib";
  WriteFileAtomically(path, "first version");
  EXPECT_EQ(ReadWholeFile(path), "first version");
  WriteFileAtomically(path, std::string("second\0version", 14));
  EXPECT_EQ(ReadWholeFile(path), std::string("second\0version", 14));
  EXPECT_EQ(folder.Files().size(), 1u) << "no temporary file is left behind";
}

TEST(WriteFileAtomicallyTest, DyingBeforeTheRenameLeavesThePreviousFile) {
  TempFolder folder;
  const std::string path = folder.path() + "/a.dlib";
  WriteFileAtomically(path, "complete old file");
  WriteFileAtomically(path, "new file that never lands", WriteFault::kStopBeforeRename);
  EXPECT_EQ(ReadWholeFile(path), "complete old file");
  EXPECT_EQ(folder.Files().size(), 2u) << "the temporary file sits next to the old one";
  WriteFileAtomically(path, "next write");
  EXPECT_EQ(ReadWholeFile(path), "next write");
}

TEST(WriteFileAtomicallyTest, NamesTheFolderItCannotWriteIn) {
  try {
    WriteFileAtomically("/nonexistent-deformd-folder/a.dlib", "x");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "cannot create a temporary file in '/nonexistent-deformd-folder'"),
              std::string::npos)
        << e.what();
  }
}

TEST(ReadWholeFileTest, NamesAMissingFile) {
  try {
    ReadWholeFile("/nonexistent-deformd-folder/a.dlib");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open '/nonexistent-deformd-folder/a.dlib'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace deformd::planner
