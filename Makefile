# Two entry points on a fresh Debian 12 machine (as root):
#   make demo   the paper's examples end to end, on bundled defaults
#   make test   the test suite
# Both install what they need first (apt packages, .venv); the second run skips that.

APT_PACKAGES = python3-dolfinx python3-gmsh python3-meshio python3-h5py python3-scipy \
               python3-matplotlib python3-pytest python3-hypothesis python3-venv \
               python3-numba libopenblas0-pthread
VENV = .venv
FIBS = $(VENV)/bin/fibs
PY = $(VENV)/bin/python
OUT = out

.PHONY: demo test benchmarks setup apt-packages clean

# the stepper's kernels compiled once per version of stepper/ (a progress line; at once when current)
setup: apt-packages $(VENV)/.installed
	@$(PY) -m fibs.warm_up

# Debian's DOLFINx installs for /usr/bin/python3 only; OpenBLAS replaces the reference BLAS.
apt-packages:
	@dpkg -s $(APT_PACKAGES) >/dev/null 2>&1 || { apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $(APT_PACKAGES); }

$(VENV)/.installed: pyproject.toml
	/usr/bin/python3 -m venv --system-site-packages $(VENV)
	$(PY) -m pip install --no-deps --no-build-isolation --no-index -q -e .
	touch $@

demo: setup
	$(FIBS) demo --out $(OUT)

test: setup
	$(PY) -m pytest -q -p no:cacheprovider tests

benchmarks: setup
	$(PY) benchmarks/run_all.py --out $(OUT)/benchmarks

clean:
	rm -rf $(VENV) $(OUT)
