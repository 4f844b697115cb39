/* The matrix-vector products of the linear body's step, y += M x, over the rows and columns of M
 * that hold a non-zero.  FMI-free.
 *
 * A block mostly non-zero is stored dense and column-major, so that a product is a sum of scaled
 * columns: independent multiply-adds that gcc -O2 vectorizes, where a row's dot product would wait
 * on its one running sum at every term.  A sparse block (most outputs see a few states only) is
 * stored as compressed columns: only its non-zeros are read, which keeps a step's data in the
 * cache.  Either way each y[i] adds its terms in column order, so a result does not depend on the
 * vector width of the processor.
 */
#ifndef BLOCK_H
#define BLOCK_H

#define BLOCK_LANES 4  /* a dense column is added 4 rows at a time: gcc -O2 vectorizes that group */

typedef struct {
    int rows, cols;     /* kept rows and columns */
    int *row;           /* where kept row r goes in y */
    int *column;        /* which entry of x kept column c multiplies */
    int dense;
    int stride;         /* dense: rows rounded up to BLOCK_LANES (padding rows are zero) */
    double *value;      /* dense: stride x cols, column-major; sparse: the non-zeros, column by column */
    int *start;         /* sparse: column c's non-zeros are value[start[c] .. start[c + 1] - 1] */
    int *target;        /* sparse: the y index of each non-zero */
} Block;

/* The rows pick[0 .. count-1] (NULL: 0 .. count-1) of the row-major M of `cols` columns, row k
 * going to y[k].  0, or -1 when out of memory. */
int block_from(Block *b, int count, const int *pick, const double *M, int cols);

/* y += M x; `work` holds at least count + BLOCK_LANES values. */
void block_add(const Block *b, const double *restrict x, double *restrict y, double *restrict work);

void block_free(Block *b);

#endif
