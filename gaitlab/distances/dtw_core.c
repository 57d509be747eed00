/*
 * Dynamic time warping core of gaitlab.distances.dtw, called through ctypes by dtw_backend.py;
 * built by pip install as the extension gaitlab.distances._dtw_core, else at run time into the
 * cache (gaitlab/compiled.py has the one recipe for both).
 *
 * Symmetric step pattern: a path cell (i, j) is entered from (i-1, j-1), (i-1, j) or (i, j-1),
 * each step adding the local cost of the cell it enters, weight 1. The admissible cells of row i
 * are the interval lo[i]..hi[i] (the band, computed in Python). Among equal cumulative costs the
 * diagonal step is preferred, then (i-1, j), then (i, j-1). Alongside the cumulative cost the
 * number of cells of the chosen path is carried, so the path-length normalisation needs no
 * backtracking. Rows are rolled (four rows of m doubles in `work`); `steps`, when not NULL,
 * records the step into every cell (n * m bytes) for the path.
 */
#ifdef GAITLAB_EXTENSION
#define PY_SSIZE_T_CLEAN
#include <Python.h> /* first, as Python requires */
#endif
#include <math.h>
#include <stdint.h>

#ifdef _WIN32
#define GL_EXPORT __declspec(dllexport) /* ctypes finds only exported functions */
#else
#define GL_EXPORT
#endif
#ifndef GAITLAB_SOURCE_TAG
#define GAITLAB_SOURCE_TAG ""
#endif

#define STEP_DIAGONAL 0
#define STEP_UP 1
#define STEP_LEFT 2
#define STEP_START 3

static double local_cost(const double *a, const double *b, int64_t d, int euclidean)
{
    double s = 0.0;
    for (int64_t k = 0; k < d; ++k) {
        double t = a[k] - b[k];
        s += t * t;
    }
    return euclidean ? sqrt(s) : s;
}

/* Total cost and path length of the optimal path; returns 0, or 1 when the band admits no path. */
GL_EXPORT
int gl_dtw(const double *x, int64_t n, const double *y, int64_t m, int64_t d, const int64_t *lo,
           const int64_t *hi, int euclidean, double *work, unsigned char *steps, double *total,
           double *length)
{
    double *prev = work, *cur = work + m, *prev_len = work + 2 * m, *cur_len = work + 3 * m;
    for (int64_t j = 0; j < m; ++j) {
        prev[j] = INFINITY;
        cur[j] = INFINITY;
        prev_len[j] = 0.0;
        cur_len[j] = 0.0;
    }
    for (int64_t i = 0; i < n; ++i) {
        if (i >= 2) { /* cur still holds row i-2: clear it */
            for (int64_t j = lo[i - 2]; j <= hi[i - 2]; ++j)
                cur[j] = INFINITY;
        }
        const double *xi = x + i * d;
        for (int64_t j = lo[i]; j <= hi[i]; ++j) {
            double best, best_len;
            unsigned char step;
            if (i == 0 && j == 0) {
                best = 0.0;
                best_len = 0.0;
                step = STEP_START;
            } else {
                double diag = (i > 0 && j > 0) ? prev[j - 1] : INFINITY;
                double up = (i > 0) ? prev[j] : INFINITY;
                double left = (j > 0) ? cur[j - 1] : INFINITY;
                if (diag <= up && diag <= left) {
                    best = diag;
                    best_len = prev_len[j - (j > 0)];
                    step = STEP_DIAGONAL;
                } else if (up <= left) {
                    best = up;
                    best_len = prev_len[j];
                    step = STEP_UP;
                } else {
                    best = left;
                    best_len = cur_len[j - 1];
                    step = STEP_LEFT;
                }
            }
            if (best == INFINITY) {
                cur[j] = INFINITY;
                cur_len[j] = 0.0;
            } else {
                cur[j] = best + local_cost(xi, y + j * d, d, euclidean);
                cur_len[j] = best_len + 1.0;
            }
            if (steps)
                steps[i * m + j] = step;
        }
        double *t = prev;
        prev = cur;
        cur = t;
        t = prev_len;
        prev_len = cur_len;
        cur_len = t;
    }
    *total = prev[m - 1];
    *length = prev_len[m - 1];
    return *total == INFINITY ? 1 : 0;
}

/* Path cells from (n-1, m-1) back to (0, 0) into path_i, path_j (room for n + m - 1); returns the count. */
GL_EXPORT
int64_t gl_backtrack(const unsigned char *steps, int64_t n, int64_t m, int64_t *path_i, int64_t *path_j)
{
    int64_t i = n - 1, j = m - 1, k = 0;
    for (;;) {
        path_i[k] = i;
        path_j[k] = j;
        ++k;
        unsigned char s = steps[i * m + j];
        if (s == STEP_START)
            break;
        if (s == STEP_DIAGONAL) {
            --i;
            --j;
        } else if (s == STEP_UP) {
            --i;
        } else {
            --j;
        }
    }
    return k;
}

/*
 * Normalised distances of many pairs. Sequence s occupies frames offsets[s] .. offsets[s] +
 * lengths[s] - 1 of `data` (d values a frame). Pair p compares sequences first[p] and second[p]
 * with the band rows band_lo/band_hi starting at band_at[p]. out[p] is total cost / path
 * length, or INFINITY when the band admits no path. `work` holds 4 * (longest second) doubles.
 */
GL_EXPORT
void gl_dtw_pairs(const double *data, const int64_t *offsets, const int64_t *lengths, int64_t d,
                  const int64_t *first, const int64_t *second, const int64_t *band_at, int64_t n_pairs,
                  const int64_t *band_lo, const int64_t *band_hi, int euclidean, double *work,
                  double *out)
{
    for (int64_t p = 0; p < n_pairs; ++p) {
        int64_t a = first[p], b = second[p];
        double total, length;
        int none = gl_dtw(data + offsets[a] * d, lengths[a], data + offsets[b] * d, lengths[b], d,
                          band_lo + band_at[p], band_hi + band_at[p], euclidean, work, 0, &total, &length);
        out[p] = none ? INFINITY : total / length;
    }
}

/* Hash of the source this library was built from, which gaitlab.compiled compares with the shipped file. */
GL_EXPORT
const char *gaitlab_source_tag(void)
{
    return GAITLAB_SOURCE_TAG;
}

#ifdef GAITLAB_EXTENSION
/*
 * A module with no Python API (dtw_backend.py calls the functions above through ctypes, which
 * releases the GIL): the init function only makes the library a valid extension module, built,
 * installed and found like any other on every platform.
 */
static struct PyModuleDef dtw_core_module = {PyModuleDef_HEAD_INIT, "_dtw_core", NULL, 0, NULL};

PyMODINIT_FUNC PyInit__dtw_core(void)
{
    return PyModule_Create(&dtw_core_module);
}
#endif
