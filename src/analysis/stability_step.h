/* The 2005 step coupling's stability (docs/model.md, "Stability of the time steppers"): u
 * and f held from the step's sample, classic RK4 in the stage-evaluated terms (dq/dt = v,
 * -c v / m). One step is y_{n+1} = (R(hL) + h phi(hL) B) y_n, R the RK4 tableau's stability
 * polynomial, phi(z) = (R(z) - 1) / z, L the stage-evaluated and B the held terms. Its
 * largest stable step for one mode (the Lanczos path) or for the whole swarm's dense
 * Jacobian (the exact path). */
#ifndef APFSIM_STABILITY_STEP_H
#define APFSIM_STABILITY_STEP_H

/* One mode: x'' = -omega2 x_n - d_held x'_n - d_stage x' over a step (x_n, x'_n held).
 * The largest h with spectral radius <= 1 of its 2 x 2 amplification (0 if none). */
double stability_step_mode_limit(double omega2, double d_held, double d_stage);

/* The whole swarm in dimension D (2 or 3): J the dense 2DN x 2DN Jacobian (column-major,
 * stability_dense.h's state order), gamma = c / m_i per robot (its stage-evaluated friction). The largest h with
 * rho(amplification) <= exp(h g), g = max(0, growth) the physical growth no step removes:
 * from guess, up by 1.5 or down by 2 to bracket the boundary, then bisection to a relative
 * 1e-6; HUGE_VAL if stable at every h tried, 0 if at none. Returns 0, or -1 (memory, LAPACK). */
int stability_step_limit(int dimension, int n_robots, const double *gamma, const double *J, double growth,
                         double guess, double *limit);

#endif
