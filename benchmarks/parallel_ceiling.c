/* Two kernels for benchmarks/parallel_ceiling.py: how much two cores of this machine give over one.
 *
 * registers: eight independent multiply-add chains, no memory traffic at all.
 * cholesky:  factor and solve a 12 x 12 symmetric positive-definite system in place, over and over
 *            (1.2 kB of data, always in L1): the arithmetic of a multibody derivative, without ours.
 * Each returns a value so that the compiler keeps the work.
 */
#include <math.h>

#define EXPORT __attribute__((visibility("default")))
#define N 12

EXPORT double registers(long n) {
    double x[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    for (long i = 0; i < n; i++)
        for (int k = 0; k < 8; k++) x[k] = x[k] * 1.0000001 + 1e-9;
    return x[0] + x[1] + x[2] + x[3] + x[4] + x[5] + x[6] + x[7];
}

EXPORT double cholesky(long n) {
    double A[N][N], L[N][N], b[N], sink = 0.0;
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) A[i][j] = (i == j) ? N + 1.0 : 1.0 / (1.0 + i + j);
    for (long r = 0; r < n; r++) {
        for (int i = 0; i < N; i++) {
            b[i] = 1.0 + 1e-9 * (double)r;
            for (int j = 0; j < N; j++) L[i][j] = A[i][j];
        }
        for (int j = 0; j < N; j++) {
            double d = L[j][j];
            for (int k = 0; k < j; k++) d -= L[j][k] * L[j][k];
            L[j][j] = sqrt(d);
            for (int i = j + 1; i < N; i++) {
                double s = L[i][j];
                for (int k = 0; k < j; k++) s -= L[i][k] * L[j][k];
                L[i][j] = s / L[j][j];
            }
        }
        for (int i = 0; i < N; i++) {
            for (int k = 0; k < i; k++) b[i] -= L[i][k] * b[k];
            b[i] /= L[i][i];
        }
        for (int i = N - 1; i >= 0; i--) {
            for (int k = i + 1; k < N; k++) b[i] -= L[k][i] * b[k];
            b[i] /= L[i][i];
        }
        sink += b[0];
    }
    return sink;
}
