/* C reference for rigdyn's workload W3 (benchmark code, not a rigdyn dependency): the Fig. 6.23 study,
 * the wave-excited pendulum of Eq. 6.15 run uncontrolled and with the wait-and-act (predictive)
 * controller, every Table 6.1 case, on rigdyn's lane layout.
 *
 * It is rigdyn's compiled loop (pendulum/predictive.py, pendulum/lanes.py, core/fastmath.py) written
 * out by hand, operation for operation, so that both compute the same numbers:
 *
 *   - the schedule: the smoothed wave (kept components) summed from phasors rotated by exp(i nu_k h)
 *     once per step, a Schmitt trigger at +-threshold, the extreme of each excursion, the first and
 *     the unfinished last excursion left out, pairs (major peak, the valley after it) as step indices;
 *   - the lanes: LANES members (tasks: each member uncontrolled, then controlled) in structure of
 *     arrays, members innermost, one RK4 step of every lane at a time with phasor forcing
 *     (exp(i nu_k h / 2) twice per step) and the branch-free polynomial sine; each lane its own step
 *     index and state machine FREE -> (peak: save state and phasors) PREDICT -> (valley: e, u) FREE or
 *     (restore the peak, u held) PUSH -> (valley) FREE; the phasors renormalised every 512 steps of
 *     the lane's own index; a lane that ends takes the next task;
 *   - the rounding: rigdyn's kernels are compiled with contraction allowed (numba's fastmath
 *     {"contract"}), and LLVM fuses a product feeding an add or subtract into one multiply-add. This
 *     file is built with -ffp-contract=off and writes each of those fma()s out as LLVM forms them
 *     (which product of a*b + c*d it fuses was read off the compiled kernels, case by case); numba's
 *     LLVM also fuses c*c + s*s in renormalise_lane, compiled without the flag, so that has one too.
 *
 * Members are independent of the lane they ran in, so the results do not depend on the threads.
 *
 * Build: gcc -O3 -march=native -ffp-contract=off -fno-trapping-math -fopenmp wave_wait_act.c -o wave_wait_act -lm
 *   (-fno-trapping-math changes no value: it lets gcc vectorise floor in the lane loop)
 * Usage: wave_wait_act INPUT OUTPUT
 *   INPUT (doubles): cases, gamma, peak_frequency, then per case:
 *     members, r, n_steps, h, r_kept, threshold, ctl[4] (k_nd, e_min, push sign, |u| limit),
 *     amp2[r] (b_k nu_k^2), rc[r], rs[r] (cos, sin of nu_k h / 2, as numpy computes them),
 *     kept[r_kept] (component indices), amp_kept[r_kept] (b_k), freq_kept[r_kept] (nu_k),
 *     then per member theta0, theta'0, phi[r]
 *   OUTPUT (doubles), per case and member: R uncontrolled, R controlled, effort, pushes, decisions,
 *     steps uncontrolled, steps controlled, status uncontrolled, status controlled
 * Prints: seconds (schedule and integration, not the file I/O).
 */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "binary_io.h"

#define LANES 16
#define RENORMALISE_EVERY 512
#define OUT_FIELDS 9
enum { IDLE = -1, FREE = 0, PREDICT = 1, PUSH = 2 };
static const int64_t NEVER = (int64_t)1 << 62;

/* rigdyn.core.fastmath: three-part pi, Taylor coefficients */
static double PI_1, PI_2, PI_3;
static const double INV_PI = 1.0 / 3.141592653589793116;
static const double S[10] = {-1.0 / 51090942171709440000.0, 1.0 / 121645100408832000.0, -1.0 / 355687428096000.0,
                             1.0 / 1307674368000.0,        -1.0 / 6227020800.0,        1.0 / 39916800.0,
                             -1.0 / 362880.0,              1.0 / 5040.0,               -1.0 / 120.0,
                             1.0 / 6.0};

static double split(double value, int keep_bits) {
  int e;
  double m = frexp(value, &e);
  return ldexp(floor(ldexp(m, keep_bits)), e - keep_bits);
}

static inline double vsin(double x) {
  double k = floor(fma(x, INV_PI, 0.5));
  double r = fma(-k, PI_3, fma(-k, PI_2, fma(-k, PI_1, x)));
  double sign = fma(-2.0, fma(-2.0, floor(0.5 * k), k), 1.0);
  double r2 = r * r;
  double p = S[0]; /* written out: a loop here would keep the lane loop from vectorising */
  p = fma(p, r2, S[1]), p = fma(p, r2, S[2]), p = fma(p, r2, S[3]), p = fma(p, r2, S[4]);
  p = fma(p, r2, S[5]), p = fma(p, r2, S[6]), p = fma(p, r2, S[7]), p = fma(p, r2, S[8]);
  p = fma(p, r2, S[9]);
  return sign * fma(-(r * r2), p, r);
}

typedef struct {
  int members, r, rk;
  int64_t n_steps, capacity;
  double h, threshold, ctl[4];
  const double *amp2, *rc, *rs, *kept, *amp_k, *freq_k, *rows; /* rows: theta0, theta'0, phi[r] */
  int64_t *peaks, *valleys, *pairs;
  double *out;
} Case;

/* --- the schedule (predictive._schedule_block) --- */

static void emit(int j, double sign, int64_t index, char *first, int64_t *pending, int64_t *peaks,
                 int64_t *valleys, int64_t *pairs, int64_t cap, int *status) {
  if (first[j]) {
    first[j] = 0;
    return;
  }
  if (sign > 0) {
    pending[j] = index;
  } else if (pending[j] >= 0) {
    int64_t q = pairs[j];
    if (q < cap) {
      peaks[j * cap + q] = pending[j];
      valleys[j * cap + q] = index;
      pairs[j] = q + 1;
    } else {
      *status = 1;
    }
    pending[j] = -1;
  }
}

static int schedule_block(const Case *cs, int lo, int hi) {
  int rk = cs->rk, r = cs->r;
  int64_t cap = cs->capacity;
  double h = cs->h, thr = cs->threshold;
  double *c = calloc((size_t)rk * LANES, sizeof(double)), *s = calloc((size_t)rk * LANES, sizeof(double));
  double *rcf = malloc(rk * sizeof(double)), *rsf = malloc(rk * sizeof(double));
  int64_t *lp = calloc((size_t)LANES * cap, sizeof(int64_t)), *lv = calloc((size_t)LANES * cap, sizeof(int64_t));
  int64_t lpairs[LANES] = {0}, pending[LANES], where[LANES] = {0};
  double y[LANES], sign[LANES] = {0}, extreme[LANES] = {0};
  char first[LANES], flip[LANES];
  int status = 0;
  for (int k = 0; k < rk; k++) {
    rcf[k] = cos(cs->freq_k[k] * h);
    rsf[k] = sin(cs->freq_k[k] * h);
  }
  for (int k = 0; k < rk; k++)
    for (int j = 0; j < hi - lo; j++) {
      double phi = cs->rows[(size_t)(lo + j) * (2 + r) + 2 + (int)cs->kept[k]];
      c[k * LANES + j] = cos(phi);
      s[k * LANES + j] = sin(phi);
    }
  for (int j = 0; j < LANES; j++) {
    pending[j] = -1;
    first[j] = 1;
  }
  for (int64_t n = 0; n <= cs->n_steps; n++) {
    for (int j = 0; j < LANES; j++) y[j] = 0.0;
    for (int k = 0; k < rk; k++) {
      double a = cs->amp_k[k], cr = rcf[k], sr = rsf[k];
      double *ck = c + k * LANES, *sk = s + k * LANES;
#pragma omp simd
      for (int j = 0; j < LANES; j++) {
        double cc = ck[j], ss = sk[j];
        y[j] = fma(a, cc, y[j]);
        ck[j] = fma(cc, cr, -(ss * sr));
        sk[j] = fma(ss, cr, cc * sr);
      }
    }
    int found = 0;
    for (int j = 0; j < LANES; j++) {
      double sg = sign[j], v = y[j];
      int better = sg * v > sg * extreme[j];
      extreme[j] = better ? v : extreme[j];
      where[j] = better ? n : where[j];
      flip[j] = (sg * v < -thr) | ((sg == 0.0) & (fabs(v) > thr));
      found |= flip[j];
    }
    if (found)
      for (int j = 0; j < hi - lo; j++) {
        if (!flip[j]) continue;
        if (sign[j] == 0.0) {
          if (fabs(y[j]) > thr) {
            sign[j] = y[j] > 0 ? 1.0 : -1.0;
            extreme[j] = y[j];
            where[j] = n;
          }
          continue;
        }
        emit(j, sign[j], where[j], first, pending, lp, lv, lpairs, cap, &status);
        sign[j] = -sign[j];
        extreme[j] = y[j];
        where[j] = n;
      }
    if ((n + 1) % RENORMALISE_EVERY == 0)
      for (int k = 0; k < rk; k++)
#pragma omp simd
        for (int j = 0; j < LANES; j++) {
          double cc = c[k * LANES + j], ss = s[k * LANES + j];
          double g = fma(-0.5, fma(cc, cc, ss * ss), 1.5);
          c[k * LANES + j] = cc * g;
          s[k * LANES + j] = ss * g;
        }
  }
  for (int j = 0; j < hi - lo; j++) {
    cs->pairs[lo + j] = lpairs[j];
    memcpy(cs->peaks + (size_t)(lo + j) * cap, lp + (size_t)j * cap, lpairs[j] * sizeof(int64_t));
    memcpy(cs->valleys + (size_t)(lo + j) * cap, lv + (size_t)j * cap, lpairs[j] * sizeof(int64_t));
  }
  free(c), free(s), free(rcf), free(rsf), free(lp), free(lv);
  return status;
}

/* --- the lanes (predictive._run_group) --- */

static inline double sgn(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

static inline double phase_error(double theta, double sense) { /* Python's float %, then - pi */
  const double two_pi = 2.0 * 3.141592653589793116;
  double a = sense * theta, m = fmod(a, two_pi);
  if (m != 0.0) {
    if ((m < 0) != (two_pi < 0)) m += two_pi;
  } else {
    m = copysign(0.0, two_pi);
  }
  return m - 3.141592653589793116;
}

static inline double push_of(double error, double sense, double duration, const double *ctl) {
  if (sense == 0.0 || !(ctl[1] < error && error <= 0.0) || duration <= 0.0) return 0.0;
  double u = ctl[2] * sense * ctl[0] * fabs(error) / duration;
  return fmax(-ctl[3], fmin(ctl[3], u));
}

static inline int64_t next_event(int64_t n, int64_t n_steps, int mode, int64_t pair, int64_t pairs,
                                 const int64_t *peaks, const int64_t *valleys) {
  int64_t nxt = (n / RENORMALISE_EVERY + 1) * RENORMALISE_EVERY;
  if (n_steps < nxt) nxt = n_steps;
  if (mode == FREE && pair < pairs) {
    if (peaks[pair] < nxt) nxt = peaks[pair];
  } else if (mode == PREDICT || mode == PUSH) {
    if (valleys[pair] < nxt) nxt = valleys[pair];
  }
  return nxt;
}

typedef struct {
  double th[LANES], om[LANES], u[LANES], th_p[LANES], om_p[LANES], used[LANES];
  int64_t n[LANES], nxt[LANES], task[LANES], pair[LANES], count[LANES][3];
  int mode[LANES];
  double *c, *s, *c_p, *s_p;
} Lanes;

static void load(Lanes *L, int j, int64_t t, const Case *cs) {
  int r = cs->r;
  int64_t m = t / 2, cap = cs->capacity;
  const double *row = cs->rows + (size_t)m * (2 + r);
  L->task[j] = t;
  L->th[j] = row[0];
  L->om[j] = row[1];
  L->u[j] = 0.0;
  for (int k = 0; k < r; k++) {
    L->c[k * LANES + j] = cos(row[2 + k]);
    L->s[k * LANES + j] = sin(row[2 + k]);
  }
  L->n[j] = 0;
  L->mode[j] = FREE;
  L->pair[j] = (t % 2) ? 0 : cs->pairs[m]; /* an uncontrolled lane has no peaks left to act on */
  L->used[j] = 0.0;
  L->count[j][0] = L->count[j][1] = L->count[j][2] = 0;
  L->nxt[j] = next_event(0, cs->n_steps, FREE, L->pair[j], cs->pairs[m], cs->peaks + m * cap,
                         cs->valleys + m * cap);
}

static void finish(const Lanes *L, int j, const Case *cs) {
  int64_t t = L->task[j], m = t / 2;
  int controlled = (int)(t % 2);
  double *o = cs->out + (size_t)m * OUT_FIELDS;
  double th0 = cs->rows[(size_t)m * (2 + cs->r)];
  double tau2 = (double)cs->n_steps * cs->h;
  o[controlled] = fabs(L->th[j] - th0) / (2.0 * tau2); /* peak_frequency: checked to be 2 in main */
  if (controlled) {
    o[2] = L->used[j] / ((double)cs->n_steps * cs->h);
    o[3] = (double)L->count[j][0];
    o[4] = (double)L->count[j][1];
  }
  o[5 + controlled] = (double)L->count[j][2];
  o[7 + controlled] = (isfinite(L->th[j]) && isfinite(L->om[j])) ? 0.0 : 3.0;
}

static void run_group(const Case *cs, int64_t lo, int64_t hi, double gamma) {
  int r = cs->r;
  int64_t cap = cs->capacity, n_steps = cs->n_steps;
  double h = cs->h, half = 0.5 * h, sixth = h / 6.0;
  Lanes L;
  memset(&L, 0, sizeof L);
  L.c = calloc((size_t)r * LANES, sizeof(double));
  L.s = calloc((size_t)r * LANES, sizeof(double));
  L.c_p = calloc((size_t)r * LANES, sizeof(double));
  L.s_p = calloc((size_t)r * LANES, sizeof(double));
  for (int j = 0; j < LANES; j++) {
    L.task[j] = -1;
    L.mode[j] = IDLE;
    L.nxt[j] = NEVER;
  }
  int64_t queue = lo;
  int active = 0;
  for (int j = 0; j < LANES; j++)
    if (queue < hi) {
      load(&L, j, queue++, cs);
      active++;
    }
  double f0[LANES], fh[LANES], f1[LANES];
  while (active > 0) {
    /* lanes.step_lanes: advance_forcing, then rk4_lane per lane */
    for (int j = 0; j < LANES; j++) f0[j] = fh[j] = f1[j] = 1.0;
    for (int k = 0; k < r; k++) {
      double a = cs->amp2[k], cr = cs->rc[k], sr = cs->rs[k];
      double *ck = L.c + k * LANES, *sk = L.s + k * LANES;
#pragma omp simd
      for (int j = 0; j < LANES; j++) {
        double cc = ck[j], ss = sk[j];
        f0[j] = fma(-a, cc, f0[j]);
        double c1 = fma(cc, cr, -(ss * sr));
        double s1 = fma(cc, sr, ss * cr); /* LLVM fuses this product here, the first in the next line */
        fh[j] = fma(-a, c1, fh[j]);
        double cn = fma(c1, cr, -(s1 * sr));
        double sn = fma(s1, cr, c1 * sr);
        f1[j] = fma(-a, cn, f1[j]);
        ck[j] = cn;
        sk[j] = sn;
      }
    }
    double *restrict th = L.th, *restrict om = L.om;
    const double *restrict uu = L.u;
#pragma omp simd
    for (int j = 0; j < LANES; j++) {
      double x = th[j], v = om[j], u = uu[j];
      double k1v = fma(-f0[j], vsin(x), fma(-gamma, v, u));
      double x2 = fma(half, v, x), v2 = fma(half, k1v, v);
      double k2v = fma(-fh[j], vsin(x2), fma(-gamma, v2, u));
      double x3 = fma(half, v2, x), v3 = fma(half, k2v, v);
      double k3v = fma(-fh[j], vsin(x3), fma(-gamma, v3, u));
      double x4 = fma(h, v3, x), v4 = fma(h, k3v, v);
      double k4v = fma(-f1[j], vsin(x4), fma(-gamma, v4, u));
      th[j] = fma(sixth, fma(2.0, v3, fma(2.0, v2, v)) + v4, x);
      om[j] = fma(sixth, fma(2.0, k3v, fma(2.0, k2v, k1v)) + k4v, v);
    }
    for (int j = 0; j < LANES; j++) {
      L.n[j] += 1;
      if (L.n[j] != L.nxt[j]) continue;
      int64_t t = L.task[j], m = t / 2, nn = L.n[j];
      const int64_t *pk = cs->peaks + m * cap, *vl = cs->valleys + m * cap;
      int64_t pm = cs->pairs[m];
      if (nn % RENORMALISE_EVERY == 0) /* lanes.renormalise_lane (fused as well, whatever its comment says) */
        for (int k = 0; k < r; k++) {
          double cc = L.c[k * LANES + j], ss = L.s[k * LANES + j];
          double g = fma(-0.5, fma(cc, cc, ss * ss), 1.5);
          L.c[k * LANES + j] = cc * g;
          L.s[k * LANES + j] = ss * g;
        }
      if (nn == n_steps) {
        L.count[j][2] += nn;
        finish(&L, j, cs);
        if (queue < hi) {
          load(&L, j, queue++, cs);
        } else {
          L.task[j] = -1, L.mode[j] = IDLE, L.nxt[j] = NEVER;
          L.th[j] = L.om[j] = L.u[j] = 0.0;
          for (int k = 0; k < r; k++) L.c[k * LANES + j] = L.s[k * LANES + j] = 0.0;
          active--;
        }
        continue;
      }
      int64_t q = L.pair[j];
      if (L.mode[j] == FREE && q < pm && nn == pk[q]) {
        L.th_p[j] = L.th[j], L.om_p[j] = L.om[j];
        for (int k = 0; k < r; k++) {
          L.c_p[k * LANES + j] = L.c[k * LANES + j];
          L.s_p[k * LANES + j] = L.s[k * LANES + j];
        }
        L.mode[j] = PREDICT;
      } else if (L.mode[j] == PREDICT && nn == vl[q]) {
        double sense = sgn(L.om_p[j]);
        double error = phase_error(L.th[j], sense);
        double duration = (double)(vl[q] - pk[q]) * h;
        double push = push_of(error, sense, duration, cs->ctl);
        L.count[j][1] += 1;
        if (push != 0.0) { /* back to the peak, run the interval again with the push */
          L.count[j][2] += nn - pk[q];
          L.th[j] = L.th_p[j], L.om[j] = L.om_p[j], L.n[j] = pk[q];
          for (int k = 0; k < r; k++) {
            L.c[k * LANES + j] = L.c_p[k * LANES + j];
            L.s[k * LANES + j] = L.s_p[k * LANES + j];
          }
          L.u[j] = push;
          L.used[j] = fma(fabs(push), duration, L.used[j]);
          L.count[j][0] += 1;
          L.mode[j] = PUSH;
        } else {
          L.mode[j] = FREE;
          L.pair[j] = q + 1;
        }
      } else if (L.mode[j] == PUSH && nn == vl[q]) {
        L.u[j] = 0.0;
        L.mode[j] = FREE;
        L.pair[j] = q + 1;
      }
      L.nxt[j] = next_event(L.n[j], n_steps, L.mode[j], L.pair[j], pm, pk, vl);
    }
  }
  free(L.c), free(L.s), free(L.c_p), free(L.s_p);
}

int main(int argc, char **argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: %s INPUT OUTPUT\n", argv[0]);
    return 2;
  }
  PI_1 = split(M_PI, 32);
  PI_2 = split(M_PI - PI_1, 32);
  PI_3 = ((M_PI - PI_1) - PI_2) + 1.2246467991473532e-16;
  size_t count;
  double *in = read_doubles(argv[1], &count);
  if (!in || count < 3) {
    fprintf(stderr, "cannot read the input file %s\n", argv[1]);
    return 2;
  }
  int n_cases = (int)in[0];
  double gamma = in[1];
  if (in[2] != 2.0) {
    fprintf(stderr, "peak_frequency %g: this reference assumes 2\n", in[2]);
    return 2;
  }
  Case *cases = calloc(n_cases, sizeof(Case));
  size_t at = 3, total = 0;
  for (int i = 0; i < n_cases; i++) {
    Case *cs = cases + i;
    if (at + 10 > count) goto bad;
    cs->members = (int)in[at], cs->r = (int)in[at + 1], cs->n_steps = (int64_t)in[at + 2], cs->h = in[at + 3];
    cs->rk = (int)in[at + 4], cs->threshold = in[at + 5];
    memcpy(cs->ctl, in + at + 6, 4 * sizeof(double));
    at += 10;
    int r = cs->r, rk = cs->rk;
    if (at + 3 * (size_t)r + 3 * (size_t)rk + (size_t)cs->members * (2 + r) > count) goto bad;
    cs->amp2 = in + at, cs->rc = in + at + r, cs->rs = in + at + 2 * r;
    at += 3 * r;
    cs->kept = in + at, cs->amp_k = in + at + rk, cs->freq_k = in + at + 2 * rk;
    at += 3 * rk;
    cs->rows = in + at;
    at += (size_t)cs->members * (2 + r);
    double fmax_k = 0.0;
    for (int k = 0; k < rk; k++) fmax_k = fmax(fmax_k, cs->freq_k[k]);
    cs->capacity = (int64_t)(fmax_k * cs->n_steps * cs->h / M_PI) + 4; /* as wave_schedule */
    cs->peaks = calloc((size_t)cs->members * cs->capacity, sizeof(int64_t));
    cs->valleys = calloc((size_t)cs->members * cs->capacity, sizeof(int64_t));
    cs->pairs = calloc(cs->members, sizeof(int64_t));
    cs->out = calloc((size_t)cs->members * OUT_FIELDS, sizeof(double));
    total += cs->members;
  }
  if (at != count) goto bad;
  int threads = omp_get_max_threads(), failed = 0;
  double start = omp_get_wtime();
  for (int i = 0; i < n_cases; i++) { /* rigdyn: one job per case, schedule then lanes */
    Case *cs = cases + i;
    int blocks = (cs->members + LANES - 1) / LANES;
#pragma omp parallel for schedule(static) reduction(| : failed)
    for (int b = 0; b < blocks; b++) {
      int lo = b * LANES, hi = lo + LANES < cs->members ? lo + LANES : cs->members;
      failed |= schedule_block(cs, lo, hi);
    }
    int64_t tasks = 2 * (int64_t)cs->members;
    int groups = (int)((tasks + LANES - 1) / LANES);
    if (groups > threads) groups = threads;
    if (groups < 1) groups = 1;
#pragma omp parallel for schedule(static, 1)
    for (int g = 0; g < groups; g++) run_group(cs, g * tasks / groups, (g + 1) * tasks / groups, gamma);
  }
  double seconds = omp_get_wtime() - start;
  if (failed) {
    fprintf(stderr, "schedule: more excursions than the capacity\n");
    return 2;
  }
  FILE *f = fopen(argv[2], "wb");
  if (!f) return 2;
  for (int i = 0; i < n_cases; i++)
    if (fwrite(cases[i].out, sizeof(double), (size_t)cases[i].members * OUT_FIELDS, f) !=
        (size_t)cases[i].members * OUT_FIELDS)
      return 2;
  fclose(f);
  printf("seconds %.6f\n", seconds);
  (void)total;
  return 0;
bad:
  fprintf(stderr, "input file %s has %zu doubles, not the layout in the header comment\n", argv[1], count);
  return 2;
}
