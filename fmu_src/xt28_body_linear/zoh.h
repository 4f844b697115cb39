/* Exact discretization of a linear system under inputs held over a step (zero-order hold), and the
 * matrix exponential it needs.  FMI-free.
 *
 * An FMU is a shared library that must run without the importer's libraries, so there is no LAPACK
 * or SciPy to call: the matrix exponential is written here, as scaling and squaring with a Padé
 * approximant (Higham 2005), and checked against scipy.linalg.expm by tests/test_body_linear.py.
 */
#ifndef ZOH_H
#define ZOH_H

/* E = expm(M) for the n x n row-major M: the algorithm of N. J. Higham, "The scaling and squaring
 * method for the matrix exponential revisited", SIAM J. Matrix Anal. Appl. 26(4), 2005, pp.
 * 1179-1193 (Algorithm 2.3: the [m/m] Padé approximant, m in {3, 5, 7, 9, 13}, chosen from the
 * 1-norm of M, scaling by 2^-s only for m = 13), whose backward error is below the unit round-off
 * in exact arithmetic.  Returns 0, or -1 when out of memory, M is not finite, or the Padé
 * denominator is singular to working precision. */
int matrix_exponential(int n, const double *M, double *E);

/* The zero-order-hold discretization of dx/dt = A x + B u over a step h with u held:
 *     x(t + h) = Ad x(t) + Bd u,   Ad = expm(A h),   Bd = (integral_0^h expm(A s) ds) B,
 * exact for inputs constant over the step.  Both come from one exponential of the augmented matrix
 * (C. Moler and C. Van Loan, "Nineteen dubious ways to compute the exponential of a matrix,
 * twenty-five years later", SIAM Review 45(1), 2003, section 10):
 *     expm([[A, B], [0, 0]] h) = [[Ad, Bd], [0, I]].
 * A is nx x nx, B nx x nu, Ad nx x nx, Bd nx x nu, all row-major.  Returns 0, or -1 as
 * matrix_exponential. */
int zoh_discretize(int nx, int nu, const double *A, const double *B, double h, double *Ad, double *Bd);

#endif
