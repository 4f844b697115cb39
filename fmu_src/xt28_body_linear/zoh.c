/* The matrix exponential by scaling and squaring with a Padé approximant, and the zero-order-hold
 * discretization (zoh.h).  Dense row-major matrices; the sizes of a vehicle model (tens of states and
 * inputs) make an exponential cost well under a millisecond, paid once per step size. */
#include "zoh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Higham (2005), Table 2.3: the largest 1-norm for which the [m/m] Padé approximant of degree m
 * keeps the backward error below 2^-53, and Padé coefficients b_0..b_m of each degree. */
static const double THETA[5] = {1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                                2.097847961257068e0, 5.371920351148152e0};
static const int DEGREE[5] = {3, 5, 7, 9, 13};
static const double PADE_3[4] = {120.0, 60.0, 12.0, 1.0};
static const double PADE_5[6] = {30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0};
static const double PADE_7[8] = {17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0};
static const double PADE_9[10] = {17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0,
                                  2162160.0, 110880.0, 3960.0, 90.0, 1.0};
static const double PADE_13[14] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                                   1187353796428800.0, 129060195264000.0, 10559470521600.0,
                                   670442572800.0, 33522128640.0, 1323241920.0, 40840800.0, 960960.0,
                                   16380.0, 182.0, 1.0};

static void multiply(int n, const double *X, const double *Y, double *Z)
{
    memset(Z, 0, (size_t)n * (size_t)n * sizeof *Z);
    for (int i = 0; i < n; i++)
        for (int k = 0; k < n; k++) {
            const double x = X[(size_t)i * n + k];
            if (x == 0.0) continue;
            const double *y = Y + (size_t)k * n;
            double *z = Z + (size_t)i * n;
            for (int j = 0; j < n; j++) z[j] += x * y[j];
        }
}

static double norm_1(int n, const double *X)
{
    double largest = 0.0;
    for (int j = 0; j < n; j++) {
        double column = 0.0;
        for (int i = 0; i < n; i++) column += fabs(X[(size_t)i * n + j]);
        if (column > largest || isnan(column)) largest = column;
    }
    return largest;
}

/* Z = sum_k c[k] X_k (+ c_identity I), over `count` matrices. */
static void combine(int n, double *Z, int count, const double *const *X, const double *c, double c_identity)
{
    const size_t size = (size_t)n * (size_t)n;
    for (size_t e = 0; e < size; e++) {
        double sum = 0.0;
        for (int k = 0; k < count; k++) sum += c[k] * X[k][e];
        Z[e] = sum;
    }
    for (int i = 0; i < n; i++) Z[(size_t)i * n + i] += c_identity;
}

/* Solve P X = Q for X (into Q) by LU with partial pivoting; P is overwritten.  -1 when singular. */
static int solve(int n, double *P, double *Q)
{
    for (int k = 0; k < n; k++) {
        int pivot = k;
        for (int i = k + 1; i < n; i++)
            if (fabs(P[(size_t)i * n + k]) > fabs(P[(size_t)pivot * n + k])) pivot = i;
        if (!(fabs(P[(size_t)pivot * n + k]) > 0.0)) return -1;
        if (pivot != k)
            for (int j = 0; j < n; j++) {
                double t = P[(size_t)k * n + j];
                P[(size_t)k * n + j] = P[(size_t)pivot * n + j];
                P[(size_t)pivot * n + j] = t;
                t = Q[(size_t)k * n + j];
                Q[(size_t)k * n + j] = Q[(size_t)pivot * n + j];
                Q[(size_t)pivot * n + j] = t;
            }
        for (int i = k + 1; i < n; i++) {
            const double factor = P[(size_t)i * n + k] / P[(size_t)k * n + k];
            if (factor == 0.0) continue;
            for (int j = k; j < n; j++) P[(size_t)i * n + j] -= factor * P[(size_t)k * n + j];
            for (int j = 0; j < n; j++) Q[(size_t)i * n + j] -= factor * Q[(size_t)k * n + j];
        }
    }
    for (int k = n - 1; k >= 0; k--)
        for (int j = 0; j < n; j++) {
            double sum = Q[(size_t)k * n + j];
            for (int i = k + 1; i < n; i++) sum -= P[(size_t)k * n + i] * Q[(size_t)i * n + j];
            Q[(size_t)k * n + j] = sum / P[(size_t)k * n + k];
        }
    return 0;
}

/* U (odd part) and V (even part) of the [m/m] Padé approximant r_m(X) = (V - U)^-1 (V + U), from the
 * powers X2 = X^2, X4, X6 (and X8 for m = 9); `work` holds one n x n matrix. */
static void pade_parts(int n, int m, const double *X, const double *X2, const double *X4, const double *X6,
                       const double *X8, double *U, double *V, double *work)
{
    if (m == 13) {
        const double *b = PADE_13;
        const double *high[3] = {X6, X4, X2};
        const double odd_high[3] = {b[13], b[11], b[9]}, even_high[3] = {b[12], b[10], b[8]};
        const double odd_low[3] = {b[7], b[5], b[3]}, even_low[3] = {b[6], b[4], b[2]};
        combine(n, work, 3, high, odd_high, 0.0);
        multiply(n, X6, work, V);                              /* X6 (b13 X6 + b11 X4 + b9 X2) */
        combine(n, work, 3, high, odd_low, b[1]);
        for (size_t e = 0; e < (size_t)n * n; e++) work[e] += V[e];
        multiply(n, X, work, U);
        combine(n, work, 3, high, even_high, 0.0);
        multiply(n, X6, work, V);                              /* X6 (b12 X6 + b10 X4 + b8 X2) */
        combine(n, work, 3, high, even_low, b[0]);
        for (size_t e = 0; e < (size_t)n * n; e++) V[e] += work[e];
        return;
    }
    const double *b = m == 3 ? PADE_3 : m == 5 ? PADE_5 : m == 7 ? PADE_7 : PADE_9;
    const double *powers[4] = {X2, X4, X6, X8};
    double odd[4] = {0}, even[4] = {0};
    const int count = (m - 1) / 2;                             /* X2 .. X^(m-1) */
    for (int k = 0; k < count; k++) {
        odd[k] = b[2 * k + 3];
        even[k] = b[2 * k + 2];
    }
    combine(n, work, count, powers, odd, b[1]);
    multiply(n, X, work, U);
    combine(n, V, count, powers, even, b[0]);
}

int matrix_exponential(int n, const double *M, double *E)
{
    const size_t size = (size_t)n * (size_t)n;
    if (n <= 0) return 0;
    const double norm = norm_1(n, M);
    if (!isfinite(norm)) return -1;
    int m = 13, s = 0;
    for (int k = 0; k < 4; k++)
        if (norm <= THETA[k]) {
            m = DEGREE[k];
            break;
        }
    if (m == 13 && norm > THETA[4]) s = (int)ceil(log2(norm / THETA[4]));
    double *block = malloc(7 * size * sizeof *block);
    if (!block) return -1;
    double *X = block, *X2 = X + size, *X4 = X2 + size, *X6 = X4 + size, *X8 = X6 + size,
           *U = X8 + size, *V = U + size;
    const double scale = ldexp(1.0, -s);
    for (size_t e = 0; e < size; e++) X[e] = M[e] * scale;
    multiply(n, X, X, X2);
    if (m >= 5) multiply(n, X2, X2, X4);
    if (m >= 7) multiply(n, X4, X2, X6);
    if (m == 9) multiply(n, X6, X2, X8);
    pade_parts(n, m, X, X2, X4, X6, X8, U, V, E);
    for (size_t e = 0; e < size; e++) {
        const double u = U[e], v = V[e];
        X2[e] = v - u;                                         /* the denominator, overwritten by solve */
        E[e] = v + u;
    }
    int status = solve(n, X2, E);
    for (int k = 0; k < s && status == 0; k++) {
        multiply(n, E, E, X);
        memcpy(E, X, size * sizeof *E);
    }
    free(block);
    if (status == 0)
        for (size_t e = 0; e < size; e++)
            if (!isfinite(E[e])) return -1;
    return status;
}

int zoh_discretize(int nx, int nu, const double *A, const double *B, double h, double *Ad, double *Bd)
{
    const int n = nx + nu;
    double *M = calloc((size_t)n * (size_t)n * 2 + 1, sizeof *M);
    if (!M) return -1;
    double *E = M + (size_t)n * n;
    for (int i = 0; i < nx; i++) {
        for (int j = 0; j < nx; j++) M[(size_t)i * n + j] = A[(size_t)i * nx + j] * h;
        for (int j = 0; j < nu; j++) M[(size_t)i * n + nx + j] = B[(size_t)i * nu + j] * h;
    }
    const int status = matrix_exponential(n, M, E);
    if (status == 0)
        for (int i = 0; i < nx; i++) {
            memcpy(Ad + (size_t)i * nx, E + (size_t)i * n, (size_t)nx * sizeof *Ad);
            memcpy(Bd + (size_t)i * nu, E + (size_t)i * n + nx, (size_t)nu * sizeof *Bd);
        }
    free(M);
    return status;
}
