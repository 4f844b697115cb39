/* Dense or compressed-column products of the linear body's step (block.h). */
#include "block.h"

#include <stdlib.h>
#include <string.h>

#define DENSE_SHARE 0.5  /* a block with at least this share of non-zeros is stored dense */

void block_free(Block *b)
{
    free(b->row);
    free(b->column);
    free(b->value);
    free(b->start);
    free(b->target);
    memset(b, 0, sizeof *b);
}

static double entry(const double *M, const int *pick, int k, int cols, int j)
{
    return M[(size_t)(pick ? pick[k] : k) * (size_t)cols + (size_t)j];
}

static int fill_dense(Block *b, const double *M, const int *pick, int cols)
{
    b->dense = 1;
    b->stride = (b->rows + BLOCK_LANES - 1) / BLOCK_LANES * BLOCK_LANES;
    b->value = calloc((size_t)b->stride * (size_t)b->cols + 1, sizeof *b->value);
    if (!b->value) return -1;
    for (int r = 0; r < b->rows; r++)
        for (int c = 0; c < b->cols; c++)
            b->value[(size_t)c * b->stride + r] = entry(M, pick, b->row[r], cols, b->column[c]);
    return 0;
}

static int fill_sparse(Block *b, const double *M, const int *pick, int cols, size_t nonzero)
{
    b->start = malloc(((size_t)b->cols + 1) * sizeof *b->start);
    b->value = malloc((nonzero + 1) * sizeof *b->value);
    b->target = malloc((nonzero + 1) * sizeof *b->target);
    if (!b->start || !b->value || !b->target) return -1;
    int e = 0;
    for (int c = 0; c < b->cols; c++) {
        b->start[c] = e;
        for (int r = 0; r < b->rows; r++) {
            const double v = entry(M, pick, b->row[r], cols, b->column[c]);
            if (v == 0.0) continue;
            b->value[e] = v;
            b->target[e++] = b->row[r];
        }
    }
    b->start[b->cols] = e;
    return 0;
}

int block_from(Block *b, int count, const int *pick, const double *M, int cols)
{
    size_t nonzero = 0;
    block_free(b);
    b->row = malloc(((size_t)count + 1) * sizeof *b->row);
    b->column = malloc(((size_t)cols + 1) * sizeof *b->column);
    if (!b->row || !b->column) return -1;
    for (int k = 0; k < count; k++) {
        size_t in_row = 0;
        for (int j = 0; j < cols; j++) in_row += entry(M, pick, k, cols, j) != 0.0;
        if (in_row) b->row[b->rows++] = k;
        nonzero += in_row;
    }
    for (int j = 0; j < cols; j++) {
        int kept = 0;
        for (int r = 0; r < b->rows && !kept; r++) kept = entry(M, pick, b->row[r], cols, j) != 0.0;
        if (kept) b->column[b->cols++] = j;
    }
    if ((double)nonzero >= DENSE_SHARE * (double)b->rows * (double)b->cols) return fill_dense(b, M, pick, cols);
    return fill_sparse(b, M, pick, cols, nonzero);
}

__attribute__((target_clones("avx2", "default")))  /* 4 lanes where the processor has them */
static void add_dense(const Block *b, const double *restrict x, double *restrict y, double *restrict work)
{
    const int stride = b->stride;
    memset(work, 0, (size_t)stride * sizeof *work);
    for (int c = 0; c < b->cols; c++) {
        const double xj = x[b->column[c]];
        if (xj == 0.0) continue;
        const double *restrict column = b->value + (size_t)c * stride;
        for (int r = 0; r < stride; r += BLOCK_LANES) {
            work[r] += column[r] * xj;
            work[r + 1] += column[r + 1] * xj;
            work[r + 2] += column[r + 2] * xj;
            work[r + 3] += column[r + 3] * xj;
        }
    }
    for (int r = 0; r < b->rows; r++) y[b->row[r]] += work[r];
}

static void add_sparse(const Block *b, const double *restrict x, double *restrict y)
{
    for (int c = 0; c < b->cols; c++) {
        const double xj = x[b->column[c]];
        if (xj == 0.0) continue;
        for (int e = b->start[c]; e < b->start[c + 1]; e++) y[b->target[e]] += b->value[e] * xj;
    }
}

void block_add(const Block *b, const double *restrict x, double *restrict y, double *restrict work)
{
    if (b->rows == 0) return;
    if (b->dense)
        add_dense(b, x, y, work);
    else
        add_sparse(b, x, y);
}
