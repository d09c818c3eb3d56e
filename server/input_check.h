#pragma once
// Untrusted input files are read once in a child process first (this executable, run as
// `smokevisd --check-input ...`), with a memory limit and a time limit, so that a file which
// crashes or exhausts its reader — OpenVDB's, on a corrupt .vdb, can corrupt the heap or allocate
// gigabytes from a bad header count — takes the child down and the daemon answers with an error.
// Only a file the child read completely is then read by the daemon itself.
#include <string>

namespace smokevis::server {

// The executable run as the child (smokevisd's main sets /proc/self/exe). Unset (unit tests of
// the server's parts), the checks below do nothing and the files are read in-process only.
void setInputCheckExecutable(const std::string& path);

// Reads the scene file `scene_json` (and every file it names) in a child. Throws InputError:
// the child's own (file, field, message), or "could not be read safely" when the child died or
// ran out of time or memory.
void checkSceneInChild(const std::string& scene_json);
// The same for one grid of a .vdb keyframe.
void checkVdbInChild(const std::string& vdb, const std::string& grid);

// The child's side: `smokevisd --check-input scene FILE` or `--check-input vdb FILE GRID`.
// Exit 0 = read and valid; 2 = an InputError, written to stderr as file, field and message on
// three lines; 3 = another error.
int runInputCheck(int argc, char** argv);

inline constexpr double kInputCheckSeconds = 120;
inline constexpr unsigned long long kInputCheckMemoryBytes = 8ULL << 30;  // address space of the child

}  // namespace smokevis::server
