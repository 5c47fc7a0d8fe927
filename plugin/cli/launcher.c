/* wellspaced: starts the command-line tool, wellspaced-cli beside this file, with glibc's malloc
 * on transparent huge pages (GLIBC_TUNABLES glibc.malloc.hugetlb=1, appended to any tunables
 * already set; a setting of the user's for glibc.malloc.hugetlb wins). glibc reads its tunables
 * only when a process starts, hence a launcher: static, so that it costs one execve (0.9 ms)
 * and no dynamic loading.
 *
 * Why: a fresh 4 KiB page costs a fault of about 8 microseconds on this virtual machine, and
 * the pipeline's vectors, OpenVDB's nodes and the thread arenas' heaps take thousands of them.
 * On huge pages (perf stat -r 10, twice each, against wellspaced-cli started directly): page
 * faults 940-1200 -> 650-790 on the 10^5-seed cube, 1065 -> 730 on the 10^6 one, 3950-4000 ->
 * 1910-2120 on bench/run's graded scene; the whole process 45.7-46.8 -> 42.1-42.4 ms, 0.239-0.244
 * -> 0.232-0.234 s and 0.321-0.323 -> 0.308-0.309 s. The seeds are the same bytes.
 *
 * Exit codes: the tool's, or 1 if it cannot be started (the message names its path). */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define TOOL "wellspaced-cli"
#define HUGE_PAGES_TUNABLE "glibc.malloc.hugetlb"
#define HUGE_PAGES_SETTING HUGE_PAGES_TUNABLE "=1"

int main(int argc, char** argv) {
  (void)argc;
  char tool[PATH_MAX];
  const ssize_t length = readlink("/proc/self/exe", tool, sizeof tool - 1);
  if (length < 0) {
    fprintf(stderr, "wellspaced: cannot find its own file (/proc/self/exe: %s)\n", strerror(errno));
    return 1;
  }
  tool[length] = '\0';
  char* slash = strrchr(tool, '/');
  const size_t directory = slash ? (size_t)(slash - tool) + 1 : 0;
  if (directory + sizeof TOOL > sizeof tool) {
    fprintf(stderr, "wellspaced: the path of %s is too long\n", tool);
    return 1;
  }
  memcpy(tool + directory, TOOL, sizeof TOOL);

  const char* tunables = getenv("GLIBC_TUNABLES");
  if (!tunables || !*tunables) {
    setenv("GLIBC_TUNABLES", HUGE_PAGES_SETTING, 1);
  } else if (!strstr(tunables, HUGE_PAGES_TUNABLE)) {
    const size_t size = strlen(tunables) + sizeof ":" HUGE_PAGES_SETTING;
    char* joined = malloc(size);
    if (joined) {
      snprintf(joined, size, "%s:%s", tunables, HUGE_PAGES_SETTING);
      setenv("GLIBC_TUNABLES", joined, 1);
      free(joined);
    }
  }
  execv(tool, argv);
  fprintf(stderr, "wellspaced: cannot run %s (%s)\n", tool, strerror(errno));
  return 1;
}
