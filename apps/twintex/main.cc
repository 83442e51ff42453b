// twintex: photo-real textures for piece-wise planar building proxies (TwinTex, TOG 2023).
#include <fmt/format.h>
#include <malloc.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <string>

#include "commands.h"
#include "twintex/core/error.h"
#include "twintex/core/progress.h"
#include "twintex/io/file_util.h"

// glibc hands every image-sized buffer (over 128 KB) back to the kernel when it is freed, so
// each new cv::Mat page-faults afresh: on castle-P19 that was a third of the run time (perf:
// 5 s of 11 s in the kernel). Keep freed memory for reuse instead; the peak is unchanged.
// One arena for all threads: with one per thread, what one thread freed the others could not
// reuse, and the peak was the sum of the threads' own peaks (synthetic block, --memory 1:
// 1.67 GB with an arena per thread, 1.83 GB with two, 1.05 GB with one; castle-P19 12.5 s
// against 13.1 s). Buffers of 4 MB and more (a large plane's images and masks, a decoded photo)
// are still mapped and unmapped on their own: kept in the one heap, their holes were what the
// next plane's differently sized buffers could not reuse (herz-jesu-P8 peak RSS 412-433 MB
// with a 32 MB threshold, 410-420 MB with 4 MB, alternating, 5 runs each; same times).
void KeepFreedMemory() {
  mallopt(M_MMAP_THRESHOLD, 4 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 256 << 20);
  mallopt(M_ARENA_MAX, 1);
}

// Transparent huge pages for the heap (glibc's malloc.hugetlb tunable: malloc advises the kernel
// to back what it maps with 2 MB pages). The tunable is read only at start-up: the `twintex`
// launcher (launcher/launcher.cc) sets it before it starts this program; run directly, the
// program sets it in the environment and executes itself again, once. A malloc.hugetlb the user
// set is left as it is (GLIBC_TUNABLES=glibc.malloc.hugetlb=0 turns this off). Page faults on a
// plane's image-sized buffers were 6-8 % of castle-P19's and herz-jesu-P8's CPU (perf).
void UseHugePages(char** argv) {
  const char* set = std::getenv("GLIBC_TUNABLES");
  const std::string tunables = set ? set : "";
  if (tunables.find("glibc.malloc.hugetlb") != std::string::npos) return;
  const std::string value =
      (tunables.empty() ? "" : tunables + ":") + std::string("glibc.malloc.hugetlb=1");
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);  // returns only where it failed: go on without
}

int main(int argc, char** argv) {
  UseHugePages(argv);
  // Before any thread starts, so that every thread leaves the termination signals to the
  // watcher, which removes temporary output.
  twintex::InstallInterruptHandler();
  KeepFreedMemory();
  CLI::App app{"twintex: textures for abstracted building models from calibrated photos"};
  app.require_subcommand(1);
  app.fallthrough();  // -q/-v after the subcommand too, as users type them
  bool quiet = false, verbose = false;
  app.add_flag("-q,--quiet", quiet, "Only errors and warnings on stderr");
  app.add_flag("-v,--verbose", verbose, "More detail on stderr");
  app.set_version_flag("--version", "twintex 0.1.0");
  spdlog::set_default_logger(spdlog::stderr_color_st("twintex"));
  spdlog::set_pattern("%^[%l]%$ %v");
  app.parse_complete_callback([&] {
    twintex::SetVerbosity(quiet     ? twintex::Verbosity::kQuiet
                          : verbose ? twintex::Verbosity::kVerbose
                                    : twintex::Verbosity::kNormal);
  });
  twintex::cli::RegisterInfo(&app);
  twintex::cli::RegisterConvert(&app);
  twintex::cli::RegisterTexture(&app);
  twintex::cli::RegisterSynth(&app);
  twintex::cli::RegisterEval(&app);
  twintex::cli::RegisterInpaint(&app);
  twintex::cli::RegisterDataset(&app);
  twintex::cli::RegisterConfig(&app);
  twintex::cli::RegisterReport(&app);
  twintex::cli::RegisterView(&app);
  twintex::cli::RegisterMasks(&app);
  twintex::cli::RegisterTiles(&app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const twintex::InputError& e) {
    std::fprintf(stderr, "twintex: error: %s\n", e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // Output locations the system refuses (permissions, a file where a folder is needed, ...).
    std::fprintf(stderr, "twintex: error: %s: %s\n", e.path1().string().c_str(),
                 e.code().message().c_str());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "twintex: error: out of memory (the input asks for more than this "
                 "machine has; see views.max_texture_size)\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "twintex: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
