#pragma once
// Untrusted input files are read once in a child process first (this executable, run as
// `smokevisd --check-input ...` or `smokevis --check-input ...`), with a memory limit and a time
// limit, so that a file which crashes or exhausts its reader — OpenVDB's, on a corrupt .vdb, can
// corrupt the heap or allocate gigabytes from a bad header count — takes the child down and the
// daemon (or the in-process client) answers with an error naming the file. Only a file the child
// read completely is then read by the program itself.
#include <string>

namespace smokevis {

// The executable run as the child and its name in messages (the mains of smokevisd and smokevis
// set /proc/self/exe). Unset (unit tests of the parts), the checks below do nothing and the files
// are read in-process only.
void setInputCheckExecutable(const std::string& path, const std::string& program);

// Reads the scene file `scene_json` (and every file it names) in a child. Throws InputError:
// the child's own (file, field, message), or "could not be read safely" when the child died or
// ran out of time or memory.
void checkSceneInChild(const std::string& scene_json);
// The same for one grid of a .vdb keyframe.
void checkVdbInChild(const std::string& vdb, const std::string& grid);

// The child's side: `PROGRAM --check-input scene FILE` or `PROGRAM --check-input vdb FILE GRID`.
// Exit 0 = read and valid; 2 = an InputError, written to stderr as file, field and message on
// three lines; 3 = another error.
int runInputCheck(int argc, char** argv);

// Marks the file being read while it lives (Medium::readKeyframe), so that a child killed by its
// reader names that file rather than the scene that lists it. A no-op outside the child.
class ReadingInputFile {
 public:
  explicit ReadingInputFile(const std::string& path);
  ~ReadingInputFile();
  ReadingInputFile(const ReadingInputFile&) = delete;
  ReadingInputFile& operator=(const ReadingInputFile&) = delete;
};

inline constexpr double kInputCheckSeconds = 120;
inline constexpr unsigned long long kInputCheckMemoryBytes = 8ULL << 30;  // address space of the child

}  // namespace smokevis
