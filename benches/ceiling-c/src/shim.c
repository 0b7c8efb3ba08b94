// Exposes the sweep of the C ceiling (../shared/data/bench/ceiling/gibbs.c, included here
// unchanged) and its command-line program through FFI. Compiled twice by build.rs: with and
// without -DNOCOUNT, hence the suffixed names.
#ifdef NOCOUNT
#define main mlnc_ceiling_main_nocount
#define MLNC_SWEEP mlnc_ceiling_sweep_nocount
#else
#define main mlnc_ceiling_main_count
#define MLNC_SWEEP mlnc_ceiling_sweep_count
#endif
#include "gibbs.c"

// The prepared structures of one graph, built by the Rust side exactly as gibbs.c's main
// builds them (see src/lib.rs).
typedef struct {
  int n, q;
  uint32_t *rowptr, *col;
  int32_t *base;
  uint64_t *ts;
  uint64_t tc0, tc1;
  uint8_t *s, *c;
  uint32_t *cnt_s, *cnt_c;
} mlnc_view;

// `sweeps` sweeps of gibbs.c's "gather" variant; `*rng` is the wyrand state, in and out.
void MLNC_SWEEP(const mlnc_view *v, uint64_t *rng, int sweeps) {
  model_t m = {0};
  m.n = v->n;
  m.q = v->q;
  m.rowptr = v->rowptr;
  m.col = v->col;
  m.base = v->base;
  m.ts = v->ts;
  m.tc[0] = v->tc0;
  m.tc[1] = v->tc1;
  m.s = v->s;
  m.c = v->c;
  m.cnt_s = v->cnt_s;
  m.cnt_c = v->cnt_c;
  rng_t r;
  rseed(&r, *rng);
  sweep_gather(&m, &r, sweeps);
  *rng = r.s;
}
