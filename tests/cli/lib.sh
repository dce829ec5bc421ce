# Shared pieces of the command-line test scripts (tests/cli/*.sh, tests/lut/test_lut_cli.sh,
# tests/voxelize/*.sh, tests/bad_inputs/run.sh). Sourced, never run:
#   BIN="$1"                                  # the skinvdb under test (set before use)
#   . "$(dirname "$0")/../cli/lib.sh"         # ctest runs each script by its absolute path
#   skin_test_init NAME [SUBDIR...]
#   ... checks: ok / bad MESSAGE / skin_run ARGS / skin_refuse [OPTIONS] -- ARGS ...
#   skin_summary                              # last line: the script's exit status
#
# skin_test_init NAME [SUBDIR...]: TMP="${SKIN_TEST_TMP:-/tmp}/NAME.$$" and its SUBDIRs are
#   made and removed on exit (a script with more to clean sets its own EXIT trap after);
#   passed=failed=0.
# ok: one check passed. bad MESSAGE: one check failed, "FAIL: MESSAGE" on stderr.
# skin_run ARGS...: `skinvdb ARGS` exits 0 (stdout in $TMP/stdout, stderr in $TMP/stderr).
# skin_refuse [OPTIONS] -- ARGS...: `skinvdb ARGS` is refused by the convention of SPEC §8:
#   exit CODE (2 unless --code), exactly one stderr line "skinvdb: error: ..." (with --notes,
#   exactly one such line, and any other line is one of skinvdb's own "skinvdb: " notes),
#   nothing on stdout, and nothing left behind. One check (ok or bad). Options:
#     --code N       the expected exit status (default 2)
#     --grep RE      the error line matches the regex "^skinvdb: error: .*RE"
#     --names TEXT   stderr holds TEXT (a fixed string; skipped when TEXT is empty)
#     --clean DIR    DIR is empty afterwards (emptied after any failed check)
#     --absent FILE  FILE does not exist, nor a temporary (*skinvdb-tmp*) in its folder
#     --notes        see above
#   stdout and stderr stay in $TMP/stdout and $TMP/stderr for further checks.
# skin_spp N: N divided by $SKIN_TEST_SPP_DIVISOR (the sanitizer build's 8; at least 1): the
#   samples of a statistical check. skin_full_samples: true when nothing divides them (only
#   then do scripts assert the power of a check, not just its agreement).
# skin_cube_obj [open]: prints the unit cube [0, 1]^3 as an OBJ, six quads each mapping the
#   unit square (vt); with "open", without its x = 1 face (4 boundary edges).
# skin_require TOOL...: true when every TOOL is on PATH; otherwise skin_skip for each missing
#   one (a script guards what needs them: `skin_require oiiotool && { ...; }`).
# skin_skip WHAT: part of the script cannot run here (a missing tool or file). Under CI
#   (CI=true: CI must have everything tools/setup.sh installs) a failed check; elsewhere
#   "SKIP: WHAT" on stderr and the script ends as skipped (skin_summary).
# skin_summary: prints "P passed, F failed" (", S skipped" when something was); returns 1
#   when a check failed, else 77 when something was skipped (ctest's SKIP_RETURN_CODE: the
#   test is reported "Skipped", never a silent pass), else 1 when nothing passed, else 0.

skin_test_init() {
  TMP="${SKIN_TEST_TMP:-/tmp}/$1.$$"
  shift
  mkdir -p "$TMP"
  local d
  for d in "$@"; do mkdir -p "$TMP/$d"; done
  trap 'rm -rf "$TMP"' EXIT
  passed=0
  failed=0
  skipped=0
}

ok() { passed=$((passed + 1)); }
bad() { failed=$((failed + 1)); echo "FAIL: $*" >&2; }

skin_run() {
  if "$BIN" "$@" >"$TMP/stdout" 2>"$TMP/stderr" </dev/null; then ok
  else bad "skinvdb $*: exit $?: $(tail -c 400 "$TMP/stderr")"; fi
}

# _skin_empty DIR: DIR's contents removed (after a failed check, so later checks start clean).
_skin_empty() { [ -n "$1" ] && [ -d "$1" ] && rm -rf "${1:?}"/* "$1"/.??* 2>/dev/null; return 0; }

skin_refuse() {
  local code=2 re="" names="" clean="" absent="" notes=0
  while [ $# -gt 0 ]; do
    case "$1" in
      --code) code="$2"; shift 2 ;;
      --grep) re="$2"; shift 2 ;;
      --names) names="$2"; shift 2 ;;
      --clean) clean="$2"; shift 2 ;;
      --absent) absent="$2"; shift 2 ;;
      --notes) notes=1; shift ;;
      --) shift; break ;;
      *) echo "skin_refuse: unknown option $1" >&2; failed=$((failed + 1)); return ;;
    esac
  done
  "$BIN" "$@" >"$TMP/stdout" 2>"$TMP/stderr" </dev/null
  local rc=$?
  local what="skinvdb $*" why=""
  local errors; errors=$(grep -c '^skinvdb: error: ' "$TMP/stderr")
  # Progress lines of stages that ran past a second ("load: done in 1.2s", "render: 40% (...)")
  # come before an error on a loaded machine; they are not part of the message.
  local lines; lines=$(grep -cvE '^[a-z][a-z :-]*: (done in [0-9.]+s|[0-9]+% \()' "$TMP/stderr")
  if [ "$rc" -ne "$code" ]; then why="exit $rc, expected $code ($(head -c 400 "$TMP/stderr"))"
  elif [ "$notes" -eq 0 ] && [ "$lines" -ne 1 ]; then
    why="$(wc -l <"$TMP/stderr") stderr lines, expected 1: $(head -c 600 "$TMP/stderr")"
  elif [ "$errors" -ne 1 ]; then why="$errors error lines, expected 1: $(head -c 600 "$TMP/stderr")"
  elif [ "$notes" -eq 1 ] && grep -vE '^[a-z][a-z :-]*: (done in [0-9.]+s|[0-9]+% \()' "$TMP/stderr" | grep -qv '^skinvdb: '; then
    why="stray stderr lines: $(head -c 600 "$TMP/stderr")"
  elif [ -n "$re" ] && ! grep -q "^skinvdb: error: .*$re" "$TMP/stderr"; then why="'$(cat "$TMP/stderr")' lacks '$re'"
  elif [ -n "$names" ] && ! grep -qF -- "$names" "$TMP/stderr"; then why="the error does not name $names: $(cat "$TMP/stderr")"
  elif [ -s "$TMP/stdout" ]; then why="wrote to stdout on error"
  elif [ -n "$clean" ] && [ -e "$clean" ] && [ -n "$(ls -A "$clean")" ]; then why="left $(ls -A "$clean" | tr '\n' ' ')"
  elif [ -n "$absent" ] && [ -e "$absent" ]; then why="left $absent behind"
  elif [ -n "$absent" ] && ls -a "$(dirname "$absent")" | grep -q 'skinvdb-tmp'; then why="left a temporary"
  fi
  if [ -z "$why" ]; then ok; return 0; fi
  bad "$what: $why"
  _skin_empty "$clean"
  return 1
}

skin_spp() {
  local d="${SKIN_TEST_SPP_DIVISOR:-1}" n
  [ "$d" -ge 1 ] 2>/dev/null || d=1
  n=$(($1 / d))
  [ "$n" -ge 1 ] || n=1
  echo "$n"
}
skin_full_samples() { [ "${SKIN_TEST_SPP_DIVISOR:-1}" = 1 ]; }

skin_cube_obj() {
  printf 'v %s\n' "0 0 0" "1 0 0" "1 1 0" "0 1 0" "0 0 1" "1 0 1" "1 1 1" "0 1 1"
  printf 'vt %s\n' "0 0" "1 0" "1 1" "0 1"
  printf 'f %s\n' "1/1 4/4 3/3 2/2" "5/1 6/2 7/3 8/4" "1/1 2/2 6/3 5/4" "4/1 8/4 7/3 3/2" "1/1 5/2 8/3 4/4"
  [ "${1:-}" = open ] || echo "f 2/1 3/2 7/3 6/4"
}

skin_in_ci() { case "${CI:-}" in "" | false | 0) return 1 ;; *) return 0 ;; esac; }

skin_skip() {
  if skin_in_ci; then bad "$* (CI=$CI: nothing may be skipped)"
  else skipped=$((skipped + 1)); echo "SKIP: $*" >&2; fi
}

skin_require() {
  local tool missing=0
  for tool in "$@"; do
    command -v "$tool" >/dev/null 2>&1 && continue
    skin_skip "$tool not found (tools/setup.sh installs it)"
    missing=1
  done
  [ "$missing" -eq 0 ]
}

skin_summary() {
  if [ "$skipped" -gt 0 ]; then echo "$passed passed, $failed failed, $skipped skipped"
  else echo "$passed passed, $failed failed"; fi
  [ "$failed" -eq 0 ] || return 1
  [ "$skipped" -eq 0 ] || return 77
  [ "$passed" -gt 0 ]
}
