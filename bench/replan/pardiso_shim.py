"""Probe tool: MKL's PARDISO behind the pardiso-project interface that IPOPT loads.

Not part of ``make bench``. CasADi's IPOPT can load a sparse solver at run time
(``linear_solver pardiso``, ``pardisolib PATH``) if the library exports
pardiso-project's functions. Intel's MKL, from PyPI (``pip install mkl``), has
PARDISO with another signature. This module compiles a small C shim between the two
(sequential MKL, IPOPT's own choice of PARDISO's settings) and prints the arm for
``bench.replan.probe_start_options``:

    .venv/bin/pip install mkl
    .venv/bin/python -m bench.replan.pardiso_shim            # prints NAME=JSON
    .venv/bin/python -m bench.replan.probe_start_options --replans --model pump \\
        --arm "$(.venv/bin/python -m bench.replan.pardiso_shim)"

``FIREDROP_PARDISO_IPARM="1=0,10=0"`` overrides MKL's ``iparm`` entries (0-based) for
an experiment. The measurement is in bench/README.md ("What a start's iterations
cost").
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

SHIM_C = r"""
#include <dlfcn.h>
#include <stdlib.h>
#include <string.h>

typedef void (*mkl_pardiso_fn)(void *, const int *, const int *, const int *, const int *,
                               const int *, const void *, const int *, const int *, int *,
                               const int *, int *, const int *, void *, void *, int *);
typedef void (*mkl_init_fn)(void *, const int *, int *);
typedef int (*mkl_layer_fn)(int);

static mkl_pardiso_fn mkl_pardiso;
static mkl_init_fn mkl_init;

static int load_mkl(void) {
    if (mkl_pardiso) return 0;
    void *lib = dlopen(MKL_RT, RTLD_NOW | RTLD_LOCAL);
    if (!lib) return -1;
    mkl_layer_fn layer = (mkl_layer_fn)dlsym(lib, "MKL_Set_Threading_Layer");
    if (layer) layer(1); /* sequential: these systems are too small for threads */
    mkl_pardiso = (mkl_pardiso_fn)dlsym(lib, "pardiso");
    mkl_init = (mkl_init_fn)dlsym(lib, "pardisoinit");
    return (mkl_pardiso && mkl_init) ? 0 : -1;
}

/* IPOPT looks for this symbol to accept the library as pardiso-project >= 4. */
void pardiso_ipopt_newinterface(void) {}

void pardisoinit(void *pt, const int *mtype, const int *solver, int *iparm, double *dparm,
                 int *error) {
    (void)solver; (void)dparm;
    if (load_mkl() != 0) { *error = -10; return; }
    mkl_init(pt, mtype, iparm);
    *error = 0;
}

/* MKL's inputs from IPOPT's: the settings IpPardisoMKLSolverInterface makes. */
static void mkl_parameters(const int *ipopt, int *mkl) {
    memset(mkl, 0, 64 * sizeof(int));
    mkl[0] = 1;
    mkl[1] = ipopt[1] == 0 ? 0 : 2;
    mkl[5] = ipopt[5];
    mkl[7] = ipopt[7];
    mkl[9] = ipopt[9];
    mkl[10] = ipopt[10] ? 1 : 0;
    mkl[12] = ipopt[12] ? 1 : 0;
    mkl[20] = 1;
    const char *text = getenv("FIREDROP_PARDISO_IPARM");
    while (text && *text) {
        char *end;
        long index = strtol(text, &end, 10);
        if (*end != '=' || index < 0 || index > 63) break;
        mkl[index] = (int)strtol(end + 1, &end, 10);
        text = *end == ',' ? end + 1 : end;
    }
}

void pardiso(void **pt, const int *maxfct, const int *mnum, const int *mtype, const int *phase,
             const int *n, const double *a, const int *ia, const int *ja, int *perm,
             const int *nrhs, int *iparm, const int *msglvl, double *b, double *x, int *error,
             double *dparm) {
    (void)dparm;
    int mkl[64];
    mkl_parameters(iparm, mkl);
    mkl_pardiso(pt, maxfct, mnum, mtype, phase, n, a, ia, ja, perm, nrhs, mkl, msglvl, b, x,
                error);
    static const int outputs[] = {6, 13, 14, 15, 16, 17, 18, 19, 21, 22, 29};
    for (unsigned i = 0; i < sizeof outputs / sizeof *outputs; ++i)
        iparm[outputs[i]] = mkl[outputs[i]];
}
"""


def mkl_runtime() -> Path:
    """MKL's single dynamic library in this environment (the ``mkl`` wheel puts it in lib/)."""
    found = sorted(Path(sys.prefix, "lib").glob("libmkl_rt.so*"))
    if not found:
        raise SystemExit("MKL is not installed here: run `.venv/bin/pip install mkl` first")
    return found[0]


def build_shim() -> Path:
    """The compiled shim, built once into the temporary folder (not the solver cache,
    whose files :mod:`planner.compiled.codegen` watches)."""
    runtime = mkl_runtime()
    folder = Path(tempfile.gettempdir()) / "firedrop_pardiso_shim"
    folder.mkdir(parents=True, exist_ok=True)
    source, library = folder / "shim.c", folder / "libpardiso_mkl.so"
    if not library.exists() or source.read_text() != SHIM_C:
        source.write_text(SHIM_C)
        subprocess.run(
            [
                "gcc",
                "-O2",
                "-shared",
                "-fPIC",
                "-Wl,-Bsymbolic",
                f'-DMKL_RT="{runtime}"',
                "-o",
                str(library),
                str(source),
                "-ldl",
            ],
            check=True,
        )
    return library


def main() -> int:
    options = {"linear_solver": "pardiso", "pardisolib": str(build_shim())}
    print(f"mkl-pardiso={json.dumps(options)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
