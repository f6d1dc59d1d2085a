# Sourced by the SIGKILL tests: torn_rows DIR prints the CSV files in DIR holding a torn row
# (a line whose field count differs from the header's). A kill mid-write may leave one
# unterminated last line, which the resume drops: that one is not counted.
torn_rows() {
  local f bad last
  for f in "$1"/*.csv; do
    [ -f "$f" ] || continue
    bad=$(awk -F, 'NR == 1 { n = NF } NR > 1 && NF != n { c++ } END { print c + 0 }' "$f")
    last=$(tail -c 1 "$f" | od -An -c | tr -d ' ')
    if [ "$bad" -gt 1 ] || { [ "$bad" -eq 1 ] && [ "$last" = '\n' ]; }; then echo "$f ($bad torn rows)"; fi
  done
}
