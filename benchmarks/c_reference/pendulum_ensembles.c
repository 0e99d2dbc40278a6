/* Near-limit C reference for rigdyn's pendulum ensembles (benchmark code, not a rigdyn dependency).
 *
 * The same RK4 as rigdyn's ensemble engine over structure-of-arrays members, blocks of BLOCK members
 * innermost so the compiler vectorises across members, OpenMP over blocks.
 *
 *   W1: wave-excited pendulum  theta'' + gamma theta' + (1 + y''(tau)) sin theta = 0,
 *       y''(tau) = -sum_k a_k nu_k^2 cos(nu_k tau + phi_k), phases random per member, evaluated with
 *       phasor recurrences (rotate exp(i nu_k h/2) twice per step); output R = |dtheta| / (2 * tau_end).
 *   W2: basins of the harmonically excited pendulum, y'' = -p cos(w tau), grid of initial states,
 *       output a label from the mean angular velocity over the last periods (+1, -1, 0).
 *
 * Build: gcc -O3 -march=native -fopenmp pendulum_ensembles.c -o pendulum_ensembles -lm
 * Usage: pendulum_ensembles w1 MEMBERS STEPS | pendulum_ensembles w2 GRID PERIODS STEPS_PER_PERIOD
 * Prints: seconds and a checksum line.
 */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

static uint64_t mix(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
static double unit(uint64_t key, uint64_t stream) {
  return (mix(key ^ mix(stream * 0xD1B54A32D192ED03ULL)) >> 11) * (1.0 / 9007199254740992.0);
}

static double w1(int members, long steps, double *out) {
  const int r = 10;
  const double gamma = 0.01, tau_end = 600.0, h = tau_end / steps;
  double a[MAXR], nu[MAXR], ch[MAXR], sh[MAXR];
  for (int k = 0; k < r; k++) { /* a fixed multi-sine around nu = 2, total amplitude ~ 0.2 */
    nu[k] = 2.0 * (1.0 + 0.4 * k / (r - 1.0));
    a[k] = 0.2 / r / (nu[k] * nu[k]);
    ch[k] = cos(0.5 * h * nu[k]);
    sh[k] = sin(0.5 * h * nu[k]);
  }
  int blocks = (members + BLOCK - 1) / BLOCK;
  double start = omp_get_wtime();
#pragma omp parallel for schedule(static)
  for (int b = 0; b < blocks; b++) {
    double th[BLOCK], om[BLOCK], th0[BLOCK], cr[MAXR][BLOCK], ci[MAXR][BLOCK];
    for (int j = 0; j < BLOCK; j++) {
      uint64_t key = mix(0x1234ULL + b * BLOCK + j);
      th[j] = th0[j] = M_PI * (2.0 * unit(key, 0) - 1.0);
      om[j] = 2.0 * (2.0 * unit(key, 1) - 1.0);
      for (int k = 0; k < r; k++) {
        double phi = 2.0 * M_PI * unit(key, 2 + k);
        cr[k][j] = cos(phi);
        ci[k][j] = sin(phi);
      }
    }
    for (long n = 0; n < steps; n++) {
      double f0[BLOCK], fh[BLOCK], f1[BLOCK];
#pragma omp simd
      for (int j = 0; j < BLOCK; j++) f0[j] = fh[j] = f1[j] = 0.0;
      for (int k = 0; k < r; k++) {
        double c2 = a[k] * nu[k] * nu[k];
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
  if (argc < 4) {
    fprintf(stderr, "usage: %s w1 MEMBERS STEPS | w2 GRID PERIODS STEPS_PER_PERIOD\n", argv[0]);
    return 2;
  }
  double seconds, sum = 0.0;
  if (strcmp(argv[1], "w1") == 0) {
    int members = atoi(argv[2]);
    double *out = calloc(members, sizeof(double));
    seconds = w1(members, atol(argv[3]), out);
    for (int i = 0; i < members; i++) sum += out[i];
  } else {
    int grid = atoi(argv[2]);
    double *out = calloc((size_t)grid * grid, sizeof(double));
    seconds = w2(grid, atoi(argv[3]), argc > 4 ? atoi(argv[4]) : 100, out);
    for (int i = 0; i < grid * grid; i++) sum += fabs(out[i]);
  }
  printf("seconds %.6f\nchecksum %.6f\n", seconds, sum);
  return 0;
}
