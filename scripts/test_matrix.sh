#!/usr/bin/env bash
# Run the whole test suite on each Blender version given (pip's bpy), each in its own venv.
#
#   scripts/test_matrix.sh 5.0.1 5.2.4 5.3.1
#
# The default version ($DEFAULT_BLENDER) uses .venv (made by the Makefile); the others use
# .venv-<version>, created here from requirements-tools.txt and bpy==<version> with the Python
# their wheel needs (3.11 for 5.0, 3.13 for 5.1+), found by scripts/find_python.sh. A version
# whose Python is missing is reported in one line and skipped (STRICT=1 makes that a
# failure); the other versions still run. Exit 1 when any version failed. The tests run in
# $JOBS (default 2) pytest-xdist workers where the venv has pytest-xdist, else in one process.
# The versions run one after another: each already keeps both cores of a 2-core machine busy.
#
# ALONE="5.3.1" (a list of versions): those run each test module in a pytest of its own,
# its tests in reverse order (tests/conftest.py's --reverse-order), $JOBS modules at a
# time, instead of the one run: a module that passes only after another one (or only in
# its written order) fails there. It costs a Blender start per module (~1.5 s each).
set -u
cd "$(dirname "$0")/.."
default="${DEFAULT_BLENDER:-5.2.4}"
summary=()
failed=0
for version in "$@"; do
  case "$version" in
    5.0.*) want=3.11 ;;
    *) want=3.13 ;;
  esac
  if [ "$version" = "$default" ]; then
    venv=.venv
  else
    venv=".venv-$version"
  fi
  stamp="$venv/.installed"
  if [ ! -f "$stamp" ] || [ requirements-tools.txt -nt "$stamp" ]; then
    if [ "$version" = "$default" ] && [ -n "${PYTHON_DEFAULT:-}" ]; then
      py="$PYTHON_DEFAULT"
    else
      py="$(scripts/find_python.sh "$want" 2>&1)" || {
        line="Blender $version: skipped, bpy $version needs Python $want: $py"
        echo "$line"
        summary+=("$line")
        [ "${STRICT:-}" = 1 ] && failed=1
        continue
      }
    fi
    echo "Blender $version: creating $venv with $py"
    rm -rf "$venv"
    "$py" -m venv "$venv" &&
      "$venv/bin/python" -m pip install --quiet --upgrade pip &&
      if [ "$version" = "$default" ]; then
        "$venv/bin/python" -m pip install --quiet -r requirements-dev.txt
      else
        "$venv/bin/python" -m pip install --quiet "bpy==$version" -r requirements-tools.txt
      fi &&
      touch "$stamp" || {
      line="Blender $version: FAILED to create $venv"
      echo "$line"
      summary+=("$line")
      failed=1
      continue
    }
  fi
  parallel=()
  if [ "${JOBS:-2}" != 1 ] && "$venv/bin/python" -c "import xdist" 2>/dev/null; then
    parallel=(-n "${JOBS:-2}" --dist loadgroup)
  fi
  alone=0
  for v in ${ALONE:-}; do
    [ "$v" = "$version" ] && alone=1
  done
  start=$(date +%s)
  if [ "$alone" = 1 ]; then
    echo "Blender $version ($venv): each test module alone, in reverse order, ${JOBS:-2} at a time"
    logs="$(mktemp -d)"
    # One pytest per module, the largest files (the longest runs) first so the last ones
    # to finish are short; a failed module leaves its name in $logs/failed. They share one
    # fresh node cache, as the workers of one run do (safe with concurrent writers).
    mkdir "$logs/node_cache"
    ls -S tests/core/test_*.py tests/blender/test_*.py |
      CHANCE_ISLAND_NODE_CACHE="$logs/node_cache" xargs -P "${JOBS:-2}" -I{} sh -c \
      '"$0" -m pytest -q -p no:cacheprovider --reverse-order "$1" > "$2/$(echo "$1" | tr / _).log" 2>&1 || echo "$1" >> "$2/failed"' \
      "$venv/bin/python" {} "$logs"
    modules=$(ls tests/core/test_*.py tests/blender/test_*.py | wc -l)
    if [ -s "$logs/failed" ]; then
      rc=1
      for m in $(sort "$logs/failed"); do
        echo "FAILED alone, in reverse order: $m"
        grep -E "^(FAILED|ERROR)" "$logs/$(echo "$m" | tr / _).log" | head -n 10
      done
      result="$(wc -l < "$logs/failed") of $modules modules failed alone in reverse order"
    else
      rc=0
      result="$modules modules, each alone in reverse order"
    fi
    rm -rf "$logs"
  else
    echo "Blender $version ($venv): tests/core and tests/blender in one run ${parallel[*]:-}"
    log="$(mktemp)"
    "$venv/bin/python" -m pytest -q -p no:cacheprovider ${parallel[@]+"${parallel[@]}"} tests/core tests/blender 2>&1 | tee "$log" | grep -E "^(FAILED|ERROR)|passed|failed|error" | tail -n 40
    rc=${PIPESTATUS[0]}
    result="$(tail -n 1 "$log")"
    rm -f "$log"
  fi
  seconds=$(( $(date +%s) - start ))
  if [ "$rc" -ne 0 ]; then
    failed=1
    summary+=("Blender $version: FAILED in ${seconds} s ($result)")
  else
    summary+=("Blender $version: ok in ${seconds} s ($result)")
  fi
done
echo
echo "Test matrix:"
printf '  %s\n' "${summary[@]}"
exit "$failed"
