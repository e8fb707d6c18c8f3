# Shell helpers of the figure tests (sourced): png DIR NAME..., has FILE PATTERN.
# The sourcing script defines fail MESSAGE.
png() {  # png DIR NAME...: each exists, is non-empty and is a PNG
  local d=$1 x
  shift
  for x in "$@"; do
    [ -s "$d/$x" ] || fail "$d/$x missing or empty"
    [ "$(head -c 4 "$d/$x" | tail -c 3)" = PNG ] || fail "$d/$x is not a PNG"
  done
}
has() {  # has FILE PATTERN: FILE has a line matching the extended regex PATTERN
  grep -Eq -- "$2" "$1" || fail "$1 has no line matching: $2"
}
