/* malloc_probe: an LD_PRELOAD library for scripts/live_memory_bench.sh (issue 8, live memory).
 *
 * It separates the heap that is in use from the free memory glibc malloc keeps in its arenas
 * (retained after free, fragmentation), which VmRSS alone cannot tell apart. A background thread
 * of the process it is preloaded into writes, every FIV_MALLOC_PROBE_INTERVAL seconds, one line
 * to FIV_MALLOC_PROBE_DIR/malloc_<pid>.csv:
 *   t_s, vmrss_kb, arenas, arena_kb (mallinfo2 arena: sbrk/heap bytes held by all arenas),
 *   inuse_kb (uordblks), free_kb (fordblks), mmap_kb (hblkhd: chunks mmapped on their own),
 *   releasable_kb (the top chunks' keepcost), trim_released_kb
 * (glibc 2.36: mallinfo2 sums every arena; the arena count is the <heap nr=...> entries of
 * malloc_info). With FIV_MALLOC_PROBE_TRIM=1 each sample first calls malloc_trim(0) and
 * records how much VmRSS it gave back (a measurement: what periodic trimming would return).
 *
 * Only processes whose /proc/self/cmdline contains FIV_MALLOC_PROBE_MATCH (e.g.
 * "__name:=fiv_manager") start the thread, so the whole roslaunch can carry LD_PRELOAD.
 * It allocates nothing on the malloc hot path; it only reads malloc's statistics.
 *
 * Build (the bench does this itself): cc -O2 -shared -fPIC -o malloc_probe.so malloc_probe.c -lpthread
 */
#define _GNU_SOURCE
#include <malloc.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static char g_path[4096];
static double g_interval = 10.0;
static int g_trim = 0;

static long vmrss_kb(void) {
  FILE* f = fopen("/proc/self/status", "r");
  char line[256];
  long kb = -1;
  if (!f) return -1;
  while (fgets(line, sizeof line, f))
    if (strncmp(line, "VmRSS:", 6) == 0) {
      kb = strtol(line + 6, NULL, 10);
      break;
    }
  fclose(f);
  return kb;
}

static int arena_count(void) {
  char* buf = NULL;
  size_t len = 0;
  int n = 0;
  FILE* m = open_memstream(&buf, &len);
  if (!m) return -1;
  malloc_info(0, m);
  fclose(m);
  for (const char* p = buf; p && (p = strstr(p, "<heap nr=")) != NULL; ++p) ++n;
  free(buf);
  return n;
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void* probe_thread(void* arg) {
  (void)arg;
  const double t0 = now_s();
  FILE* f = fopen(g_path, "w");
  if (!f) return NULL;
  fprintf(f, "t_s,vmrss_kb,arenas,arena_kb,inuse_kb,free_kb,mmap_kb,releasable_kb,trim_released_kb\n");
  fflush(f);
  for (;;) {
    long released = 0;
    if (g_trim) {
      const long before = vmrss_kb();
      malloc_trim(0);
      released = before - vmrss_kb();
    }
    const struct mallinfo2 mi = mallinfo2();
    fprintf(f, "%.1f,%ld,%d,%zu,%zu,%zu,%zu,%zu,%ld\n", now_s() - t0, vmrss_kb(), arena_count(), mi.arena / 1024,
            mi.uordblks / 1024, mi.fordblks / 1024, mi.hblkhd / 1024, mi.keepcost / 1024, released);
    fflush(f);
    usleep((useconds_t)(g_interval * 1e6));
  }
  return NULL;
}

__attribute__((constructor)) static void probe_init(void) {
  const char* dir = getenv("FIV_MALLOC_PROBE_DIR");
  const char* match = getenv("FIV_MALLOC_PROBE_MATCH");
  if (!dir || !*dir) return;
  if (match && *match) {
    char cmd[8192];
    FILE* c = fopen("/proc/self/cmdline", "r");
    size_t n;
    if (!c) return;
    n = fread(cmd, 1, sizeof cmd - 1, c);
    fclose(c);
    for (size_t i = 0; i < n; ++i)
      if (cmd[i] == '\0') cmd[i] = ' ';
    cmd[n] = '\0';
    if (!strstr(cmd, match)) return;
  }
  const char* iv = getenv("FIV_MALLOC_PROBE_INTERVAL");
  if (iv && atof(iv) > 0) g_interval = atof(iv);
  const char* tr = getenv("FIV_MALLOC_PROBE_TRIM");
  g_trim = tr && atoi(tr) != 0;
  snprintf(g_path, sizeof g_path, "%s/malloc_%d.csv", dir, (int)getpid());
  pthread_t th;
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
  pthread_create(&th, &attr, probe_thread, NULL);
  pthread_attr_destroy(&attr);
}
