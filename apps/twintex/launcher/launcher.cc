// `twintex`, the command users run: it asks glibc for transparent huge pages on the heap and
// executes twintex-core, the program, from the same folder. glibc reads its tunables only at
// start-up; twintex-core, run directly, sets the tunable and executes itself again, which loads
// its 160 shared libraries (OpenCV's codecs bring GDAL's) twice: 0.11 s of every run. This
// launcher links none of them.
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

int main(int argc, char** argv) {
  (void)argc;
  char self[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (n <= 0) {
    std::fprintf(stderr, "twintex: cannot find where this program is: %s\n", std::strerror(errno));
    return 2;
  }
  self[n] = '\0';
  std::string core = self;
  core = core.substr(0, core.rfind('/') + 1) + "twintex-core";
  // The same rule as twintex-core's own: a malloc.hugetlb the user set is left as it is.
  const char* set = std::getenv("GLIBC_TUNABLES");
  const std::string tunables = set ? set : "";
  if (tunables.find("glibc.malloc.hugetlb") == std::string::npos)
    setenv("GLIBC_TUNABLES",
           ((tunables.empty() ? "" : tunables + ":") + "glibc.malloc.hugetlb=1").c_str(), 1);
  execv(core.c_str(), argv);
  std::fprintf(stderr, "twintex: cannot run %s: %s\n", core.c_str(), std::strerror(errno));
  return 2;
}
