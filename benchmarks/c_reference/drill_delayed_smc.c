/* C reference for rigdyn's workload W5 (benchmark code, not a rigdyn dependency): the 2-DOF
 * drill-string (stick and slip as modes) under the sliding-mode top-drive controller, the command
 * delayed by the actuator, over an ensemble of members.
 *
 * It is rigdyn's fixed-step engine (integrate/templates/fixed_step.py) written out by hand for this
 * one system, operation for operation, so that both compute the same numbers:
 *
 *   - RK4 on the grid t0 + n h; the command is evaluated once per time point (it reads the state only
 *     through its delayed copies): the two mid-step stages share it, and a step's last stage gives
 *     the next step's first;
 *   - the delayed loop state (all ten states, one lag) from a ring of grid states and derivatives,
 *     cubic Hermite between grid points, the initial state before t0;
 *   - three guards: break-away (stick: string torque - T_cf, rising), stop (slip: bit speed,
 *     falling; the reset zeroes it and sticks unless the string holds T_cf) and the controller's
 *     switching (t - next window edge, rising; switch-on zeroes the controller's seven integrals).
 *     A crossing is located on the step's cubic Hermite interpolant by the Illinois method, the state
 *     there by an RK4 sub-step, the reset applied and the rest of the step integrated in the new
 *     mode; the guard that fired is re-armed a nudge (1e-7 steps) later, and ten events within 1e-5 s
 *     end a member (EVENT_CAP), as in rigdyn;
 *   - the bit-rock law T_dr(w) with rigdyn's series of g(x) below x = 1 (same coefficients, same
 *     four interleaved Horner chains), the controller's floor and ceiling, then the actuator's.
 *
 * Members are independent and event-driven, so they are not vectorised: one member at a time per
 * thread (OpenMP, dynamic chunks), its state in registers and small arrays, its ring in the thread's
 * memory. Floating-point contraction must be off (-ffp-contract=off: numba does not fuse a*b+c into
 * an FMA either) for the two engines to round alike.
 *
 * Build: gcc -O3 -march=native -ffp-contract=off -fopenmp drill_delayed_smc.c -o drill_delayed_smc -lm
 * Usage: drill_delayed_smc INPUT OUTPUT
 *   INPUT (doubles): members, n_params, n_steps, t0, h, save_every, save_dt, tail_start, ring_size,
 *     pc0, pa0, lag_index, then per member its parameter row (n_params: rigdyn's run_params layout
 *     of the closed loop, plant | controller | actuator and sensor), then per member its initial
 *     state (10: top speed, twist, bit speed, the controller's seven integrals)
 *   OUTPUT (doubles), per member: peak-to-peak bit speed over the saved points (every save_every
 *     steps) at t >= tail_start (NaN if the member ended early), the final state (10), final mode
 *     (0 stick, 1 slip), events, status (rigdyn's Status codes)
 * Prints: seconds (the integration alone, not the file I/O).
 */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "binary_io.h"

#define NX 10             /* top speed, twist, bit speed, seven controller integrals */
#define NG 3              /* break-away, stop, switch */
#define MAX_WINDOWS 4
#define EVENT_WINDOW 10
#define MAX_EVENTS_PER_STEP 64
#define ROOT_ITERATIONS 100
#define ROOT_RTOL 1e-13
#define MAX_EVENT_RATE 1e6
#define OUT_FIELDS 14
enum { STICK = 0, SLIP = 1 };
enum { SUCCESS = 0, TERMINATED = 1, EVENT_CAP = 2, NON_FINITE = 3, DELAY_OUT_OF_RANGE = 7 };
static const int DIRECTIONS[NG] = {1, -1, 1};

/* (-1)^n / (n! (n + 3)), n = 0..22, zero-padded to 24: rigdyn's torque._SERIES, exactly (Python
 * divides the exact integers, so these are written as the doubles it gets) */
static const double SERIES[24] = {
    0x1.5555555555555p-2,  -0x1.0000000000000p-2, 0x1.999999999999ap-4,  -0x1.c71c71c71c71cp-6,
    0x1.8618618618618p-8,  -0x1.1111111111111p-10, 0x1.43a2730abee4dp-13, -0x1.4ce19ae67b348p-16,
    0x1.2e9e8cd187470p-19, -0x1.ed284dc73b445p-23, 0x1.6c2d84445b072p-26, -0x1.ebe062daa97dfp-30,
    0x1.320e7665ec4e6p-33, -0x1.6124613a86d09p-37, 0x1.7bd9af92da276p-41, -0x1.7ea9fe9f51571p-45,
    0x1.6a8619a46801ap-49, -0x1.44239268d576fp-53, 0x1.126741b37fe2ap-57, -0x1.b92563801d367p-62,
    0x1.519297d390c9fp-66, -0x1.ecf6949269c97p-71, 0x1.582d8de5c1f22p-75, 0.0};

/* ---- the model: p = [law(6) | J_t, c_t, J, c, k | controller (pc0...) | actuator, sensor (pa0...)] */

static inline double decay_shape(double x) {
  if (fabs(x) < 1.0) {
    const double *c = SERIES;
    double x2 = x * x, x4 = x2 * x2;
    double a0 = c[20], a1 = c[21], a2 = c[22], a3 = c[23];
    for (int n = 16; n >= 0; n -= 4) {
      a0 = c[n] + x4 * a0;
      a1 = c[n + 1] + x4 * a1;
      a2 = c[n + 2] + x4 * a2;
      a3 = c[n + 3] + x4 * a3;
    }
    return (a0 + x * a1) + x2 * (a2 + x * a3);
  }
  return (2.0 - exp(-x) * (x * x + 2.0 * x + 2.0)) / (x * x * x);
}

static inline double breakaway(const double *p) { return (2.0 / 3.0) * p[1] * p[0]; }

static inline double slip_torque(double w, const double *p) {
  double v = w * p[5];
  double wob = p[0], ls = p[1], lk = p[2], ld = p[3], lstr = p[4];
  return (2.0 / 3.0) * lk * wob + 2.0 * wob * (ls - lk) * decay_shape(ld * v) + 0.5 * wob * lstr * v;
}

static inline double string_torque(const double *x, const double *p) { return p[9] * (x[0] - x[2]) + p[10] * x[1]; }

static inline int controller_on(double t, const double *pc) {
  for (int i = 0; i < MAX_WINDOWS; i++)
    if (pc[2 * i] <= t && t < pc[2 * i + 1]) return 1;
  return 0;
}

/* pc: [on_1, off_1, ..., on_4, off_4, T_0, floor, ceiling, law, w_d, lambda, c^, c_t^, k^, J_t^, M_c,
 * M_ct, M_k, M_Jt, delta1, delta2, kappa] */
static inline double sliding_mode(const double *y, const double *xc, const double *pc) {
  double wd = pc[12], lam = pc[13];
  double c = pc[14], ct = pc[15], k = pc[16], jt = pc[17];
  double m_c = pc[18], m_ct = pc[19], m_k = pc[20], m_jt = pc[21];
  double d1 = pc[22], d2 = pc[23], kappa = pc[24];
  double x1 = y[0], x2 = y[1], x3 = y[2];
  double s = (x1 - wd) + lam * xc[0] + lam * xc[1];
  double t_eq = (c + ct) * x1 - c * x3 + k * x2 - jt * lam * (x1 - wd) - jt * lam * (x1 - x3);
  double a = fabs(s);
  double t_sw = -(m_c * fabs(x1 - x3) * s / (a + d1 * exp(-d2 * xc[2])) +
                  m_ct * fabs(x1) * s / (a + d1 * exp(-d2 * xc[3])) +
                  m_k * fabs(x2) * s / (a + d1 * exp(-d2 * xc[4])) +
                  m_jt * lam * fabs(x1 - wd) * s / (a + d1 * exp(-d2 * xc[5])) +
                  m_jt * lam * fabs(x1 - x3) * s / (a + d1 * exp(-d2 * xc[6]))) -
                kappa * s;
  return t_eq + t_sw;
}

/* Python's min/max on two floats */
static inline double pmax(double a, double b) { return b > a ? b : a; }
static inline double pmin(double a, double b) { return b < a ? b : a; }

typedef struct {
  const double *p, *pc, *x0;
  int pa0, lag, size;
  double t0, h;
  long newest;                 /* the step being taken */
  double *ring_x, *ring_f;     /* size x NX, row n % size for step n */
  double xd[NX];               /* delayed state */
  double u, u_mid, u_end;      /* motor torque: scratch, mid-step, step end */
  double k[4][NX], tmp[NX], fb[NX], xs[NX], xe[NX];
  double g_a[NG], g_b[NG], armed[NG], arm_t[NG], times[EVENT_WINDOW];
  double z;                    /* switchings so far */
} Work;

/* the motor torque at t from the delayed state w->xd: the command one delay ago, clipped */
static inline double command(const Work *w, double t) {
  const double *p = w->p, *pc = w->pc;
  double td = t - p[w->pa0 + 5];
  double torque = controller_on(td, pc) ? sliding_mode(w->xd, w->xd + 3, pc) : pc[8];
  torque = pmin(pmax(torque, pc[9]), pc[10]);
  return pmin(pmax(torque, p[w->pa0]), p[w->pa0 + 1]);
}

static inline void rhs(const Work *w, double t, const double *x, double u, int mode, double *dx) {
  const double *p = w->p, *pc = w->pc;
  dx[0] = (u - (p[7] + p[9]) * x[0] + p[9] * x[2] - p[10] * x[1]) / p[6];
  dx[1] = x[0] - x[2];
  dx[2] = mode == SLIP ? (string_torque(x, p) - slip_torque(x[2], p)) / p[8] : 0.0;
  if (!controller_on(t, pc)) {
    for (int i = 3; i < NX; i++) dx[i] = 0.0;
    return;
  }
  double lam = pc[13], x1 = x[0], x2 = x[1], x3 = x[2];
  dx[3] = x1 - pc[12];
  dx[4] = x1 - x3;
  dx[5] = fabs(x1 - x3);
  dx[6] = fabs(x1);
  dx[7] = fabs(x2);
  dx[8] = lam * fabs(x1 - pc[12]);
  dx[9] = lam * fabs(x1 - x3);
}

/* the delayed state at t (one shared lag) into w->xd; 0 if the ring does not hold it */
static inline int delayed(Work *w, double t) {
  double s = t - w->p[w->lag];
  if (s <= w->t0) {
    for (int i = 0; i < NX; i++) w->xd[i] = w->x0[i];
    return 1;
  }
  double pos = (s - w->t0) / w->h;
  long m = (long)floor(pos + 1e-9);
  double th = pmax(pos - (double)m, 0.0);
  long newest = w->newest;
  if (m > newest || (m == newest && th > 1e-9) || newest - m >= w->size - 1) return 0;
  const double *xa = w->ring_x + (m % w->size) * NX, *fa = w->ring_f + (m % w->size) * NX;
  if (m == newest) {
    for (int i = 0; i < NX; i++) w->xd[i] = xa[i];
    return 1;
  }
  const double *xb = w->ring_x + ((m + 1) % w->size) * NX, *fbb = w->ring_f + ((m + 1) % w->size) * NX;
  double th2 = th * th, th3 = th2 * th, h = w->h;
  double c0 = 2 * th3 - 3 * th2 + 1, c1 = (th3 - 2 * th2 + th) * h, c2 = -2 * th3 + 3 * th2, c3 = (th3 - th2) * h;
  for (int i = 0; i < NX; i++) w->xd[i] = c0 * xa[i] + c1 * fa[i] + c2 * xb[i] + c3 * fbb[i];
  return 1;
}

/* the field at (t, x), the torque into *u */
static inline int deriv(Work *w, double t, const double *x, int mode, double *u, double *out) {
  int ok = delayed(w, t);
  *u = command(w, t);
  rhs(w, t, x, *u, mode, out);
  return ok;
}

/* RK4 from (t, y) over dt with w->k[0] = f(t, y) */
static inline int rk4(Work *w, double t, const double *y, double dt, int mode, double *out) {
  int ok = 1;
  for (int s = 1; s < 4; s++) {
    double c = s == 3 ? 1.0 : 0.5;
    for (int i = 0; i < NX; i++) w->tmp[i] = y[i] + c * dt * w->k[s - 1][i];
    if (s == 2)
      rhs(w, t + c * dt, w->tmp, w->u_mid, mode, w->k[2]);
    else
      ok &= deriv(w, t + c * dt, w->tmp, mode, s == 3 ? &w->u_end : &w->u_mid, w->k[s]);
  }
  for (int i = 0; i < NX; i++)
    out[i] = y[i] + (dt / 6.0) * (w->k[0][i] + 2.0 * w->k[1][i] + 2.0 * w->k[2][i] + w->k[3][i]);
  return ok;
}

/* the guards do not read the torque, so no delayed lookup for them */
static inline void guards(const Work *w, double t, const double *x, int mode, double *g) {
  g[0] = mode == STICK ? string_torque(x, w->p) - breakaway(w->p) : NAN;
  g[1] = mode == SLIP ? x[2] : NAN;
  int n = (int)w->z;
  g[2] = n >= 2 * MAX_WINDOWS ? NAN : t - w->pc[n];
}

/* guard k's reset; the new mode */
static int jump(Work *w, int k, double *x, int mode) {
  if (k == 0) return SLIP;
  if (k == 1) {
    x[2] = 0.0;
    return string_torque(x, w->p) < breakaway(w->p) ? STICK : SLIP;
  }
  if ((int)w->z % 2 == 0)
    for (int i = 3; i < NX; i++) x[i] = 0.0;
  w->z += 1.0;
  return mode;
}

static inline void arm(Work *w, const double *g, double t) {
  for (int k = 0; k < NG; k++) {
    if (w->arm_t[k] > t) continue;
    if (isnan(g[k]))
      w->armed[k] = NAN;
    else if (g[k] != 0.0)
      w->armed[k] = g[k];
  }
}

static inline int crosses(int k, double g_end, double g_armed) {
  if (isnan(g_end) || isnan(g_armed) || g_armed == 0.0) return 0;
  if (g_end != 0.0 && (g_end > 0.0) == (g_armed > 0.0)) return 0;
  int rising = g_armed < 0.0;
  return !((DIRECTIONS[k] == 1 && !rising) || (DIRECTIONS[k] == -1 && rising));
}

static inline double hermite(double th, double dt, double y0, double f0, double y1, double f1) {
  double th2 = th * th, th3 = th2 * th;
  return ((2 * th3 - 3 * th2 + 1) * y0 + (th3 - 2 * th2 + th) * dt * f0 + (-2 * th3 + 3 * th2) * y1 +
          (th3 - th2) * dt * f1);
}

/* crossing time of guard k in (lo, tb] on the Hermite interpolant over (ta, tb), Illinois method */
static double locate(Work *w, int k, double ta, const double *xa, const double *fa, double tb, const double *xb,
                     const double *fb, double lo, double glo, double ghi, int mode) {
  double hi = tb, dt = tb - ta;
  int side = 0;
  for (int it = 0; it < ROOT_ITERATIONS; it++) {
    if (hi - lo <= ROOT_RTOL * pmax(1.0, fabs(hi))) break;
    double tm = (lo * ghi - hi * glo) / (ghi - glo);
    if (!(lo < tm && tm < hi)) tm = 0.5 * (lo + hi);
    for (int i = 0; i < NX; i++) w->tmp[i] = hermite((tm - ta) / dt, dt, xa[i], fa[i], xb[i], fb[i]);
    guards(w, tm, w->tmp, mode, w->g_a);
    double gm = w->g_a[k];
    if (gm == 0.0) return tm;
    if ((gm > 0.0) == (ghi > 0.0)) {
      hi = tm, ghi = gm;
      if (side == 1) glo *= 0.5;
      side = 1;
    } else {
      lo = tm, glo = gm;
      if (side == -1) ghi *= 0.5;
      side = -1;
    }
  }
  return hi;
}

/* integrate one member from x (in place); status, events and mode out */
static int integrate(Work *w, double *x, int *mode_io, long n_steps, long save_every, double save_dt,
                     double tail_start, long *events_out, double *ptp) {
  const double t0 = w->t0, h = w->h;
  int mode = *mode_io, status = SUCCESS;
  long n_events = 0, row = 0, to_save = 0, saved = 0, tail = 0;
  double lo_w = INFINITY, hi_w = -INFINITY;
  for (int k = 0; k < NG; k++) w->armed[k] = NAN, w->arm_t[k] = -INFINITY;
  for (int i = 0; i < EVENT_WINDOW; i++) w->times[i] = -INFINITY;
  for (long n = 0; n <= n_steps; n++) {
    double t = t0 + n * h;
    if (to_save == 0) {
      if (t0 + save_dt * (double)saved >= tail_start) {
        lo_w = pmin(lo_w, x[2]), hi_w = pmax(hi_w, x[2]);
        tail++;
      }
      saved++;
      to_save = save_every;
    }
    to_save--;
    if (n == n_steps || status != SUCCESS) break;
    w->newest = n;
    double *rx = w->ring_x + row * NX, *rf = w->ring_f + row * NX;
    for (int i = 0; i < NX; i++) rx[i] = x[i];
    int ok = 1;
    if (n > 0) {
      w->u = w->u_end;
      rhs(w, t, x, w->u, mode, w->k[0]);
    } else {
      ok &= deriv(w, t, x, mode, &w->u, w->k[0]);
    }
    for (int i = 0; i < NX; i++) rf[i] = w->k[0][i];
    if (n == 0) {
      guards(w, t, x, mode, w->g_a);
      arm(w, w->g_a, t);
    } else {
      arm(w, w->g_b, t);
    }
    double ta = t, tb = t0 + (n + 1) * h;
    for (int e = 0; e <= MAX_EVENTS_PER_STEP; e++) {
      ok &= rk4(w, ta, x, tb - ta, mode, w->xs);
      guards(w, tb, w->xs, mode, w->g_b);
      int any = 0;
      for (int k = 0; k < NG; k++)
        if (w->arm_t[k] < tb && crosses(k, w->g_b[k], w->armed[k])) any = 1;
      if (!any) break;
      if (e == MAX_EVENTS_PER_STEP) {
        status = EVENT_CAP;
        break;
      }
      /* the guard that crosses first */
      int first = -1;
      double t_first = tb;
      for (int k = 0; k < NG; k++) {
        if (w->arm_t[k] >= tb || !crosses(k, w->g_b[k], w->armed[k])) continue;
        if (first < 0) deriv(w, tb, w->xs, mode, &w->u, w->fb);
        double tk = w->g_b[k] == 0.0 ? tb
                                     : locate(w, k, ta, x, w->k[0], tb, w->xs, w->fb, pmax(ta, w->arm_t[k]),
                                              w->armed[k], w->g_b[k], mode);
        if (tk < t_first || first < 0) first = k, t_first = tk;
      }
      /* to the crossing, the reset, re-arming */
      int k = first;
      double tk = t_first;
      ok &= rk4(w, ta, x, tk - ta, mode, w->xe);
      memcpy(x, w->xe, sizeof w->xe);
      double post = w->armed[k] < 0.0 ? 1.0 : -1.0;
      mode = jump(w, k, x, mode);
      n_events++;
      int slot = (int)(n_events % EVENT_WINDOW);
      if (tk - w->times[slot] < EVENT_WINDOW / MAX_EVENT_RATE) status = EVENT_CAP;
      w->times[slot] = tk;
      if (status != SUCCESS) break;
      guards(w, tk, x, mode, w->g_a);
      for (int j = 0; j < NG; j++)
        if (w->arm_t[j] <= tk) w->armed[j] = w->g_a[j];
      deriv(w, tk, x, mode, &w->u, w->k[0]);
      if (isnan(w->g_a[k])) {
        w->armed[k] = NAN, w->arm_t[k] = -INFINITY;
      } else {
        double nudge = 1e-7 * h;
        for (int i = 0; i < NX; i++) w->xe[i] = x[i] + nudge * w->k[0][i];
        guards(w, tk + nudge, w->xe, mode, w->g_a);
        int leaves = w->g_a[k] != 0.0 && (w->g_a[k] > 0.0) != (post > 0.0);
        ok &= rk4(w, tk, x, nudge, mode, w->xe);
        guards(w, tk + nudge, w->xe, mode, w->g_a);
        int back = w->g_a[k] == 0.0 || (w->g_a[k] > 0.0) == (post > 0.0);
        if (leaves && back) {
          status = EVENT_CAP;
          break;
        }
        w->armed[k] = w->g_a[k], w->arm_t[k] = tk + nudge;
      }
      ta = t_first;
    }
    if (status == SUCCESS) memcpy(x, w->xs, sizeof w->xs);
    if (!ok) status = DELAY_OUT_OF_RANGE;
    for (int i = 0; i < NX; i++)
      if (!isfinite(x[i])) status = NON_FINITE;
    row = row + 1 < w->size ? row + 1 : 0;
  }
  long expected = 0; /* the saved points at t >= tail_start of a member that ran to the end */
  for (long s = 0; s <= n_steps / save_every; s++) expected += t0 + save_dt * (double)s >= tail_start;
  *ptp = tail == expected && tail > 0 ? hi_w - lo_w : NAN;
  *mode_io = mode;
  *events_out = n_events;
  return status;
}

int main(int argc, char **argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: %s INPUT OUTPUT\n", argv[0]);
    return 2;
  }
  size_t count;
  double *in = read_doubles(argv[1], &count);
  if (!in || count < 12) {
    fprintf(stderr, "cannot read the input file %s\n", argv[1]);
    return 2;
  }
  int members = (int)in[0], n_params = (int)in[1];
  long n_steps = (long)in[2], save_every = (long)in[5];
  double t0 = in[3], h = in[4], save_dt = in[6], tail_start = in[7];
  int size = (int)in[8], pc0 = (int)in[9], pa0 = (int)in[10], lag = (int)in[11];
  if (count != 12 + (size_t)members * (n_params + NX)) {
    fprintf(stderr, "input file %s has %zu doubles, not the layout in the header comment\n", argv[1], count);
    return 2;
  }
  const double *P = in + 12, *X0 = P + (size_t)members * n_params;
  for (int j = 0; j < members; j++)
    if (P[(size_t)j * n_params + pc0 + 11] != 0.0) {
      fprintf(stderr, "member %d: the controller law is not sliding mode (law code 0)\n", j);
      return 2;
    }
  double *out = calloc((size_t)members * OUT_FIELDS, sizeof(double));
  double start = omp_get_wtime();
#pragma omp parallel
  {
    Work *w = calloc(1, sizeof(Work));
    w->ring_x = calloc((size_t)size * NX, sizeof(double));
    w->ring_f = calloc((size_t)size * NX, sizeof(double));
#pragma omp for schedule(dynamic, 4)
    for (int j = 0; j < members; j++) {
      const double *p = P + (size_t)j * n_params;
      double x[NX], ptp;
      memcpy(x, X0 + (size_t)j * NX, sizeof x);
      w->p = p, w->pc = p + pc0, w->x0 = X0 + (size_t)j * NX;
      w->pa0 = pa0, w->lag = lag, w->size = size, w->t0 = t0, w->h = h, w->z = 0.0;
      int mode = STICK;
      long events;
      int status = integrate(w, x, &mode, n_steps, save_every, save_dt, tail_start, &events, &ptp);
      double *o = out + (size_t)j * OUT_FIELDS;
      o[0] = ptp;
      memcpy(o + 1, x, sizeof x);
      o[11] = mode, o[12] = (double)events, o[13] = status;
    }
    free(w->ring_x), free(w->ring_f), free(w);
  }
  double seconds = omp_get_wtime() - start;
  if (write_doubles(argv[2], out, (size_t)members * OUT_FIELDS)) {
    fprintf(stderr, "cannot write %s\n", argv[2]);
    return 2;
  }
  printf("seconds %.6f\n", seconds);
  return 0;
}
