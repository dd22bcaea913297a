#include "deformd/planner/library/library_file.h"

#include <dirent.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utime.h>

#include <cstdlib>
#include <ctime>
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

// The temporary files in `folder` (names starting with a dot).
std::vector<std::string> Temporaries(const TempFolder& folder) {
  std::vector<std::string> temps;
  for (const std::string& f : folder.Files()) {
    if (!f.empty() && f[0] == '.') temps.push_back(f);
  }
  return temps;
}

TEST(WriteFileAtomicallyTest, AFailedWriteRemovesItsTemporaryFile) {
  TempFolder folder;
  // A folder (not empty) where the file should go: the rename over it fails.
  const std::string path = folder.path() + "/a.dlib";
  ASSERT_EQ(::mkdir(path.c_str(), 0755), 0);
  const std::string inside = path + "/keep";
  WriteFileAtomically(inside, "x");
  try {
    WriteFileAtomically(path, "never lands");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot rename " + folder.path() + "/.a.dlib.tmp-"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(Temporaries(folder).empty()) << Temporaries(folder).front();
  ::unlink(inside.c_str());
  ::rmdir(path.c_str());
}

TEST(WriteFileAtomicallyTest, TheNextWriteRemovesTheTemporaryOfAWriteThatDied) {
  TempFolder folder;
  const std::string path = folder.path() + "/a.dlib";
  WriteFileAtomically(path, "new file that never lands", WriteFault::kStopBeforeRename);
  ASSERT_EQ(Temporaries(folder).size(), 1u);
  // Age the leftover by two minutes: the process that wrote it is long gone.
  const std::string stale = folder.path() + "/" + Temporaries(folder).front();
  const std::time_t old = std::time(nullptr) - 120;
  const utimbuf times{old, old};
  ASSERT_EQ(::utime(stale.c_str(), &times), 0);
  // A write in progress right now (its temporary is fresh) keeps its file.
  WriteFileAtomically(path, "in progress", WriteFault::kStopBeforeRename);
  ASSERT_EQ(Temporaries(folder).size(), 2u);
  // Another file's leftovers are not this write's to remove.
  const std::string other = folder.path() + "/b.dlib";
  WriteFileAtomically(other, "b", WriteFault::kStopBeforeRename);
  const std::vector<std::string> before = Temporaries(folder);
  std::string other_temp;
  for (const std::string& t : before) {
    if (t.rfind(".b.dlib.tmp-", 0) == 0) other_temp = folder.path() + "/" + t;
  }
  ASSERT_FALSE(other_temp.empty());
  ASSERT_EQ(::utime(other_temp.c_str(), &times), 0);

  WriteFileAtomically(path, "next write");
  EXPECT_EQ(ReadWholeFile(path), "next write");
  const std::vector<std::string> after = Temporaries(folder);
  ASSERT_EQ(after.size(), 2u);
  for (const std::string& t : after) {
    EXPECT_NE(folder.path() + "/" + t, stale) << "the stale temporary is gone";
  }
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
