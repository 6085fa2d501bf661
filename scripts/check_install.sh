#!/usr/bin/env bash
# A plain, non-editable `pip install .` into a fresh environment, tried from an empty folder
# as a new user would: the version, the shipped scenarios, a shipped scenario run by name,
# the Gymnasium registration, no generic top-level package left in site-packages, and a build
# that prints no warning.
#   usage: bash scripts/check_install.sh [TORCH_SPEC]   (default torch==2.13.0, a CPU build)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
pip="$work/venv/bin/python -m pip"
$pip install -q --upgrade pip
$pip install -q "${1:-torch==2.13.0}"
# The package configuration must declare everything it ships: pip relays any warning of the
# build (setuptools' "Package ... is absent from the `packages` configuration", ...) as a
# BuildBackendWarning, and `make install` runs pip at -qq, where such a warning would be hidden.
$pip install -q "$root" 2>&1 | tee "$work/install.log"
if grep -q "BuildBackendWarning" "$work/install.log"; then
  echo "FAIL: the build of trailblaze warned (see above)" >&2; exit 1
fi
mkdir "$work/empty" && cd "$work/empty"
bin="$work/venv/bin"
"$bin/trailblaze" --version
"$bin/trailblaze" scenarios
"$bin/trailblaze" run quick --max-decisions 3
"$bin/python" -c "import trailblaze, gymnasium as gym; gym.make('Trailblaze/GridExplore-v0'); print('gym.make ok')"
site="$("$bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
for generic in policy sim assets scenarios; do
  if [ -e "$site/$generic" ]; then echo "FAIL: $site/$generic installed" >&2; exit 1; fi
done
echo "check_install: ok (site-packages holds trailblaze/ only)"
