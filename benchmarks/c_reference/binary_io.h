/* Reading and writing the references' input and output files: raw little-endian doubles, the
 * layout of each file described in the header comment of the reference that reads or writes it. */
#ifndef BINARY_IO_H
#define BINARY_IO_H

#include <stdio.h>
#include <stdlib.h>

/* The whole file as doubles (their number in *count), or NULL if it cannot be opened. */
static inline double *read_doubles(const char *path, size_t *count) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long bytes = ftell(f);
  fseek(f, 0, SEEK_SET);
  double *data = malloc(bytes > 0 ? bytes : 1);
  *count = fread(data, sizeof(double), bytes / sizeof(double), f);
  fclose(f);
  return data;
}

/* Write count doubles to path; nonzero if that failed. */
static inline int write_doubles(const char *path, const double *data, size_t count) {
  FILE *f = fopen(path, "wb");
  if (!f) return 1;
  size_t written = fwrite(data, sizeof(double), count, f);
  return (fclose(f) != 0) | (written != count);
}

#endif
