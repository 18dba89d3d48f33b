# Sourced by scripts/cpgjax and scripts/test: make sure cpgjax is installed in a virtual
# environment and set VENV_BIN to that environment's bin/ directory.
#
#   cpgjax_venv EXTRAS      EXTRAS: "" (the package) or "test" (the package and its test extras)
#
# Which environment: the active one when $VIRTUAL_ENV is set (the user chose it), else .venv
# in the checkout, created on first use. A system Python that is "externally managed"
# (PEP 668: Debian 12, Ubuntu 24.04) refuses `pip install` outside a virtual environment, so
# the commands never install into it. When `python3 -m venv` fails because Debian's
# python3-venv is missing, it is apt-get installed (with sudo when not root).
#
# pip runs only when needed: a stamp file in the environment records which checkout and
# which pyproject.toml (its sha256) it was installed from, so a repeated command starts at
# once. The install is editable, so edits to the code need no reinstall; a change to
# pyproject.toml (dependencies, entry points) does. Everything this prints goes to stderr,
# so `bash scripts/cpgjax ... --json` keeps stdout for the JSON document.

CPGJAX_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

_cpgjax_say() { echo "cpgjax setup: $*" >&2; }

_cpgjax_make_venv() {
  local venv="$1"
  # A half-made environment (venv without ensurepip leaves bin/python but no pip) is redone.
  if [ -f "$venv/pyvenv.cfg" ] && "$venv/bin/python" -m pip --version >/dev/null 2>&1; then
    return 0
  fi
  rm -rf "$venv"
  _cpgjax_say "creating the virtual environment $venv"
  if ! python3 -m venv "$venv" >/dev/null 2>&1; then
    rm -rf "$venv"
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    _cpgjax_say "python3 -m venv failed: installing python3-venv with apt-get"
    $sudo apt-get update -qq >&2
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq python3-venv >&2
    python3 -m venv "$venv" >&2
  fi
}

cpgjax_venv() {
  local extras="$1" venv
  if [ -n "${VIRTUAL_ENV:-}" ]; then
    venv="$VIRTUAL_ENV"
    if [ ! -x "$venv/bin/python" ]; then
      _cpgjax_say "VIRTUAL_ENV=$venv has no bin/python; deactivate it or fix it"
      return 1
    fi
  else
    venv="$CPGJAX_ROOT/.venv"
    _cpgjax_make_venv "$venv" || return 1
  fi
  VENV_BIN="$venv/bin"

  local sha stamp want
  sha="$(sha256sum "$CPGJAX_ROOT/pyproject.toml" | cut -d' ' -f1)"
  stamp="$venv/.cpgjax-installed"
  want="$CPGJAX_ROOT $sha"
  # Installed with the test extras satisfies a plain install too. -P: do not put the
  # current directory on sys.path, so the check finds the installed package, not ./cpgjax.
  if grep -qxF -e "$want test" -e "$want $extras" "$stamp" 2>/dev/null \
    && [ "$("$VENV_BIN/python" -P -c 'import importlib.util as u; s = u.find_spec("cpgjax"); print(s.origin if s else "")' 2>/dev/null)" = "$CPGJAX_ROOT/cpgjax/__init__.py" ]; then
    return 0
  fi
  local spec="$CPGJAX_ROOT"
  [ -z "$extras" ] || spec="$CPGJAX_ROOT[$extras]"
  _cpgjax_say "installing cpgjax${extras:+[$extras]} into $venv with pip (the first time: JAX, MuJoCo, ... a minute or more)"
  "$VENV_BIN/python" -m pip install -q --disable-pip-version-check -e "$spec" >&2 || return 1
  echo "$want $extras" >"$stamp"
}
