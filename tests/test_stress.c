/* test_stress: a handful of the stress matrix's scenes (small N, so they
 * stay fast under the sanitizers), each asserting the checks against their
 * independent truths: the energy balance dV + dissipated = clamp work (a
 * conservation law, integrated from the ODE callbacks and the protocol),
 * mirror symmetry of a symmetric relaxation, segment lengths, convergence
 * when the tolerance halves; and the messages a refused or capped scene gives.
 *
 * The checks live in tests/bench/ (shared with `make stress`), which the test
 * glob does not reach, so they are compiled into this file. */
#include <criterion/criterion.h>
#include <math.h>
#include <string.h>

#include "bench/bench_run.c"
#include "bench/stress_check.c"

static stress_spec small(size_t N)
{
    stress_spec s = base_spec();
    s.N = N;
    return s;
}

static void expect_all_pass(const stress_outcome *o, const char *what)
{
    cr_assert(!o->refused, "%s refused: %s", what, o->msg);
    for (int c = 0; c < STRESS_N_CHECKS; c++)
        if (!isnan(o->ratio[c]))
            cr_expect(o->ratio[c] <= 1.0, "%s: check %s ratio %g (%s)", what, stress_check_names[c], o->ratio[c], o->msg);
}

Test(stress, compression_balances_energy)
{
    stress_spec s = small(40);
    s.v0_m_s = 0.2;
    finish_spec(&s);
    stress_outcome o;
    cr_assert_eq(stress_run(&s, 60.0, &o), 0);
    expect_all_pass(&o, "compression at 20 cm/s");
    /* the clamps did work and most of it went into the fluid */
    cr_expect(o.work_J > 0.0 && o.diss_J > 0.0 && o.diss_J < o.work_J);
    /* the balance is a conservation law: it closes as the tolerance tightens */
    cr_expect(fabs(o.energy_err_J) <= 1e-2 * o.work_J, "balance %g of %g J", o.energy_err_J, o.work_J);
    cr_expect(fabs(o.energy_err_tight_J) <= 1e-3 * o.work_J, "tight balance %g of %g J", o.energy_err_tight_J,
              o.work_J);
    cr_expect(fabs(o.energy_err_tight_J) < 0.5 * fabs(o.energy_err_J));
    /* the second estimate of the dissipation, from F^T D^-1 F, agrees to its own noise */
    cr_expect(fabs(o.diss_power_J - o.diss_J) <= 0.1 * o.diss_J, "%g vs %g J", o.diss_power_J, o.diss_J);
}

Test(stress, symmetric_relaxation_stays_symmetric)
{
    stress_spec s = small(40);
    s.kind = BK_PROTO_RELAX;
    s.A0_m = 1e-2;
    finish_spec(&s);
    stress_outcome o;
    cr_assert_eq(stress_run(&s, 60.0, &o), 0);
    expect_all_pass(&o, "relaxation");
    cr_assert(!isnan(o.ratio[STRESS_SYMMETRY]), "symmetry is checked on a symmetric relaxation");
    cr_expect(o.asym_m <= 1e-9, "asymmetry %g m", o.asym_m);
    cr_expect(o.work_J == 0.0, "held clamps do no work");
    cr_expect(o.dV_J < 0.0 && fabs(o.dV_J + o.diss_J) <= 1e-2 * o.diss_J, "dV %g J, dissipated %g J", o.dV_J,
              o.diss_J);
    cr_expect(fabs(o.energy_err_tight_J) <= 1e-3 * o.diss_J, "tight balance %g J", o.energy_err_tight_J);
}

Test(stress, constant_load_work_is_load_times_displacement)
{
    stress_spec s = small(40);
    s.kind = BK_PROTO_LOAD;
    s.load_Pc = 10.0;
    finish_spec(&s);
    stress_outcome o;
    cr_assert_eq(stress_run(&s, 60.0, &o), 0);
    expect_all_pass(&o, "load 10 Pc");
    cr_expect(o.work_J > 0.0, "a load above P_c shortens the filament");
}

Test(stress, random_shapes_with_either_clamp)
{
    const struct { unsigned long seed; int clamp; } cases[] = {{1, BK_CLAMP_GHOST}, {6, BK_CLAMP_PAPER}};
    for (size_t i = 0; i < 2; i++) {
        stress_spec s = small(40);
        s.seed = cases[i].seed;
        s.clamp = cases[i].clamp;
        s.v0_m_s = 0.005;
        finish_spec(&s);
        stress_outcome o;
        cr_assert_eq(stress_run(&s, 60.0, &o), 0);
        expect_all_pass(&o, cases[i].clamp ? "random shape, paper clamp" : "random shape, ghost clamp");
        cr_expect(o.seg_min > 0.99 && o.seg_max < 1.01, "l/dl in %g..%g", o.seg_min, o.seg_max);
    }
}

Test(stress, invalid_scene_is_refused_with_its_reason)
{
    stress_spec s = small(3);
    finish_spec(&s);
    stress_outcome o;
    cr_assert_eq(stress_run(&s, 60.0, &o), 0);
    cr_expect(o.refused);
    cr_expect(strstr(o.msg, "N must be >= 4") != NULL, "message: %s", o.msg);
}

Test(stress, wall_cap_fails_the_steps_check_with_a_message)
{
    stress_spec s = small(40);
    s.v0_m_s = 0.0001;
    s.comp_frac = 0.2;
    s.atol_m = 1e-12;
    finish_spec(&s);
    stress_outcome o;
    cr_assert_eq(stress_run(&s, 1e-3, &o), 0);
    cr_expect(o.failed && isinf(o.ratio[STRESS_STEPS]));
    cr_expect(strstr(o.msg, "wall-clock cap") != NULL, "message: %s", o.msg);
}

Test(stress, matrix_covers_the_ranges)
{
    static stress_spec sp[400];
    size_t n = stress_matrix(sp, 400);
    cr_expect_geq(n, 200);
    double vmin = INFINITY, vmax = 0, Pmax = 0, Emin = INFINITY, Emax = 0, Amin = INFINITY, Amax = 0, tmax = 0;
    size_t Nmin = 100000, Nmax = 0;
    for (size_t i = 0; i < n; i++) {
        if (sp[i].kind == BK_PROTO_SPEED) { vmin = fmin(vmin, sp[i].v0_m_s); vmax = fmax(vmax, sp[i].v0_m_s); }
        if (sp[i].kind == BK_PROTO_LOAD) Pmax = fmax(Pmax, sp[i].load_Pc);
        if (sp[i].kind == BK_PROTO_RELAX) tmax = fmax(tmax, sp[i].t_end_s);
        Emin = fmin(Emin, sp[i].E_Pa); Emax = fmax(Emax, sp[i].E_Pa);
        Amin = fmin(Amin, sp[i].A0_m); Amax = fmax(Amax, sp[i].A0_m);
        Nmin = sp[i].N < Nmin ? sp[i].N : Nmin; Nmax = sp[i].N > Nmax ? sp[i].N : Nmax;
    }
    cr_expect(vmin <= 1e-4 && vmax >= 1.0, "speeds %g..%g m/s", vmin, vmax);
    cr_expect(Nmin <= 20 && Nmax >= 4000);
    cr_expect(Amin <= 1e-6 && Amax >= 3e-2);
    cr_expect(Emin <= 0.1e9 && Emax >= 200e9);
    cr_expect(Pmax >= 1000.0);
    cr_expect(tmax >= 60.0, "longest relaxation %g s", tmax);
}
