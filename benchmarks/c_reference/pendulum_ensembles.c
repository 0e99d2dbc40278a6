/* Near-limit C reference for rigdyn's pendulum ensembles (benchmark code, not a rigdyn dependency).
 *
 * The same RK4 as rigdyn's ensemble engine over structure-of-arrays members, blocks of BLOCK members
 * innermost so the compiler vectorises across members, OpenMP over blocks.
 *
 *   W1: wave-excited pendulum  theta'' + gamma theta' + (1 + y''(tau)) sin theta = 0,
 *       y''(tau) = -sum_k A_k cos(nu_k tau + phi_k), phases per member, evaluated with phasor
 *       recurrences (rotate exp(i nu_k h/2) twice per step); output R = |dtheta| / (2 * tau_end).
 *       The wave and the members' phases and initial states come from a file written by the caller,
 *       so both engines integrate the same members.
 *   W2: basins of the harmonically excited pendulum, y'' = -p cos(w tau), grid of initial states,
 *       output a label from the mean angular velocity over the last 10 periods (+1, -1, 0).
 *
 * Build: gcc -O3 -march=native -fopenmp pendulum_ensembles.c -o pendulum_ensembles -lm
 * Usage: pendulum_ensembles w1 INPUT OUTPUT | pendulum_ensembles w2 GRID PERIODS STEPS_PER_PERIOD OUTPUT
 *   INPUT (doubles): members, r, steps, tau_end, gamma, A[r], nu[r], then per member theta0, theta'0, phi[r]
 *   OUTPUT (doubles): R (W1) or the label (W2) per member
 * Prints: seconds (the integration alone, not the file I/O).
 */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "binary_io.h"

#define BLOCK 16
#define MAXR 64

/* sin that vectorises: libm's scalar sin call blocks vectorisation without -ffast-math. Cody-Waite
 * reduction by pi (two-part constant), then the odd Taylor polynomial to x^21 on [-pi/2, pi/2]
 * (truncation below 3e-16): within a few ulp of libm for |x| < 1e6. */
static inline double vsin(double x) {
  const double pi_hi = 3.141592653589793116, pi_lo = 1.2246467991473532e-16;
  double k = nearbyint(x * (1.0 / 3.141592653589793116));
  double r = (x - k * pi_hi) - k * pi_lo;
  double r2 = r * r;
  double p = -1.0 / 51090942171709440000.0;
  p = p * r2 + 1.0 / 121645100408832000.0;
  p = p * r2 - 1.0 / 355687428096000.0;
  p = p * r2 + 1.0 / 1307674368000.0;
  p = p * r2 - 1.0 / 6227020800.0;
  p = p * r2 + 1.0 / 39916800.0;
  p = p * r2 - 1.0 / 362880.0;
  p = p * r2 + 1.0 / 5040.0;
  p = p * r2 - 1.0 / 120.0;
  p = p * r2 + 1.0 / 6.0;
  double s = r - r * r2 * p;
  /* (-1)^k without a branch: the parity of k as an integer */
  long long ki = (long long)k;
  return (ki & 1) ? -s : s;
}

static double w1(int members, int r, long steps, double tau_end, double gamma, const double *a2,
                 const double *nu, const double *x0, double *out) {
  const double h = tau_end / steps;
  const int stride = 2 + r;
  double ch[MAXR], sh[MAXR];
  for (int k = 0; k < r; k++) {
    ch[k] = cos(0.5 * h * nu[k]);
    sh[k] = sin(0.5 * h * nu[k]);
  }
  int blocks = (members + BLOCK - 1) / BLOCK;
  double start = omp_get_wtime();
#pragma omp parallel for schedule(static)
  for (int b = 0; b < blocks; b++) {
    double th[BLOCK], om[BLOCK], th0[BLOCK], cr[MAXR][BLOCK], ci[MAXR][BLOCK];
    for (int j = 0; j < BLOCK; j++) {
      int m = b * BLOCK + j < members ? b * BLOCK + j : members - 1;
      const double *row = x0 + (size_t)m * stride;
      th[j] = th0[j] = row[0];
      om[j] = row[1];
      for (int k = 0; k < r; k++) {
        cr[k][j] = cos(row[2 + k]);
        ci[k][j] = sin(row[2 + k]);
      }
    }
    for (long n = 0; n < steps; n++) {
      double f0[BLOCK], fh[BLOCK], f1[BLOCK];
#pragma omp simd
      for (int j = 0; j < BLOCK; j++) f0[j] = fh[j] = f1[j] = 0.0;
      for (int k = 0; k < r; k++) {
        double c2 = a2[k];
#pragma omp simd
        for (int j = 0; j < BLOCK; j++) {
          double c = cr[k][j], s = ci[k][j];
          f0[j] -= c2 * c;
          double c1 = c * ch[k] - s * sh[k], s1 = s * ch[k] + c * sh[k];
          fh[j] -= c2 * c1;
          double cn = c1 * ch[k] - s1 * sh[k], sn = s1 * ch[k] + c1 * sh[k];
          f1[j] -= c2 * cn;
          cr[k][j] = cn;
          ci[k][j] = sn;
        }
      }
      if ((n + 1) % 512 == 0) /* renormalise the phasors, as rigdyn does */
        for (int k = 0; k < r; k++)
#pragma omp simd
          for (int j = 0; j < BLOCK; j++) {
            double g = 1.5 - 0.5 * (cr[k][j] * cr[k][j] + ci[k][j] * ci[k][j]);
            cr[k][j] *= g;
            ci[k][j] *= g;
          }
#pragma omp simd
      for (int j = 0; j < BLOCK; j++) {
        double x = th[j], v = om[j];
        double k1x = v, k1v = -gamma * v - (1.0 + f0[j]) * vsin(x);
        double x2 = x + 0.5 * h * k1x, v2 = v + 0.5 * h * k1v;
        double k2x = v2, k2v = -gamma * v2 - (1.0 + fh[j]) * vsin(x2);
        double x3 = x + 0.5 * h * k2x, v3 = v + 0.5 * h * k2v;
        double k3x = v3, k3v = -gamma * v3 - (1.0 + fh[j]) * vsin(x3);
        double x4 = x + h * k3x, v4 = v + h * k3v;
        double k4x = v4, k4v = -gamma * v4 - (1.0 + f1[j]) * vsin(x4);
        th[j] = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        om[j] = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
      }
    }
    for (int j = 0; j < BLOCK; j++)
      if (b * BLOCK + j < members) out[b * BLOCK + j] = fabs(th[j] - th0[j]) / (2.0 * tau_end);
  }
  return omp_get_wtime() - start;
}

static double w2(int grid, int periods, int per_period, double *out) {
  const double gamma = 0.01, w = 2.0, p = 0.2, period = 2.0 * M_PI / w, h = period / per_period;
  const double cw = cos(0.5 * h * w), sw = sin(0.5 * h * w);
  int members = grid * grid, blocks = (members + BLOCK - 1) / BLOCK;
  long steps = (long)periods * per_period, tail = 10L * per_period;
  double start = omp_get_wtime();
#pragma omp parallel for schedule(static)
  for (int b = 0; b < blocks; b++) {
    double th[BLOCK], om[BLOCK], mark[BLOCK];
    for (int j = 0; j < BLOCK; j++) {
      int m = b * BLOCK + j < members ? b * BLOCK + j : members - 1;
      th[j] = -M_PI + 2.0 * M_PI * (m % grid + 0.5) / grid;
      om[j] = -3.0 + 6.0 * (m / grid + 0.5) / grid;
      mark[j] = th[j];
    }
    double c = 1.0, s = 0.0; /* cos(w tau), sin(w tau), shared by the block */
    for (long n = 0; n < steps; n++) {
      if (n == steps - tail)
        for (int j = 0; j < BLOCK; j++) mark[j] = th[j];
      double ch = c * cw - s * sw, shh = s * cw + c * sw;
      double cn = ch * cw - shh * sw, sn = shh * cw + ch * sw;
      double f0 = -p * c, fh = -p * ch, f1 = -p * cn;
#pragma omp simd
      for (int j = 0; j < BLOCK; j++) {
        double x = th[j], v = om[j];
        double k1x = v, k1v = -gamma * v - (1.0 + f0) * vsin(x);
        double x2 = x + 0.5 * h * k1x, v2 = v + 0.5 * h * k1v;
        double k2x = v2, k2v = -gamma * v2 - (1.0 + fh) * vsin(x2);
        double x3 = x + 0.5 * h * k2x, v3 = v + 0.5 * h * k2v;
        double k3x = v3, k3v = -gamma * v3 - (1.0 + fh) * vsin(x3);
        double x4 = x + h * k3x, v4 = v + h * k3v;
        double k4x = v4, k4v = -gamma * v4 - (1.0 + f1) * vsin(x4);
        th[j] = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        om[j] = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
      }
      c = cn;
      s = sn;
    }
    for (int j = 0; j < BLOCK; j++) {
      if (b * BLOCK + j >= members) continue;
      double drift = (th[j] - mark[j]) / (tail * h * w);
      out[b * BLOCK + j] = drift > 0.5 ? 1.0 : (drift < -0.5 ? -1.0 : 0.0);
    }
  }
  return omp_get_wtime() - start;
}

int main(int argc, char **argv) {
  double seconds;
  if (argc == 4 && strcmp(argv[1], "w1") == 0) {
    size_t count;
    double *in = read_doubles(argv[2], &count);
    if (!in || count < 5) {
      fprintf(stderr, "w1: cannot read the input file %s\n", argv[2]);
      return 2;
    }
    int members = (int)in[0], r = (int)in[1];
    if (r < 1 || r > MAXR || count != 5 + 2 * (size_t)r + (size_t)members * (2 + r)) {
      fprintf(stderr, "w1: input file %s has %zu doubles, not the layout in the header comment\n", argv[2], count);
      return 2;
    }
    double *out = calloc(members, sizeof(double));
    seconds = w1(members, r, (long)in[2], in[3], in[4], in + 5, in + 5 + r, in + 5 + 2 * r, out);
    if (write_doubles(argv[3], out, members)) return 2;
  } else if (argc == 6 && strcmp(argv[1], "w2") == 0) {
    int grid = atoi(argv[2]);
    double *out = calloc((size_t)grid * grid, sizeof(double));
    seconds = w2(grid, atoi(argv[3]), atoi(argv[4]), out);
    if (write_doubles(argv[5], out, (size_t)grid * grid)) return 2;
  } else {
    fprintf(stderr, "usage: %s w1 INPUT OUTPUT | w2 GRID PERIODS STEPS_PER_PERIOD OUTPUT\n", argv[0]);
    return 2;
  }
  printf("seconds %.6f\n", seconds);
  return 0;
}
