#!/usr/bin/env bash
# Print the path of a working Python MAJOR.MINOR interpreter, or one line on stderr and exit 1.
#
#   scripts/find_python.sh 3.13
#
# Looked for in order: $PYTHON_<MAJOR><MINOR> (e.g. PYTHON_313), pythonX.Y on PATH, pyenv's
# versions folder (newest patch first), /usr/local/bin, /usr/bin. A candidate counts only if it
# runs and reports that version: a pyenv shim for a version that is not active exists on PATH
# but fails when run.
set -u
want="${1:?usage: find_python.sh MAJOR.MINOR}"
var="PYTHON_${want//./}"
works() {
  [ -n "$1" ] && [ -x "$1" ] &&
    "$1" -c "import sys; sys.exit(0 if '%d.%d' % sys.version_info[:2] == '$want' else 1)" >/dev/null 2>&1
}
candidates=("${!var:-}" "$(command -v "python$want" 2>/dev/null || true)")
root="$(pyenv root 2>/dev/null || echo "${PYENV_ROOT:-$HOME/.pyenv}")"
if [ -d "$root/versions" ]; then
  while IFS= read -r dir; do
    candidates+=("$dir/bin/python$want")
  done < <(ls -d "$root/versions/$want".* "$root/versions/$want" 2>/dev/null | sort -V -r)
fi
candidates+=("/usr/local/bin/python$want" "/usr/bin/python$want")
for py in "${candidates[@]}"; do
  if works "$py"; then
    echo "$py"
    exit 0
  fi
done
echo "Python $want not found (looked at \$$var, python$want on PATH, $root/versions/$want.*, /usr/local/bin, /usr/bin)" >&2
exit 1
