#!/usr/bin/env bash
# layering: fails when a file includes a header of a higher layer.
# The order, lowest first (README, "Architecture"):
#   base < physics < io < camera < render, plot < app < cli
# physics sits on base only: it includes no io/, camera/ ... header.
set -u
cd "$(dirname "$0")/.."
rank() {
  case "$1" in
    base) echo 0 ;; physics) echo 1 ;; io) echo 2 ;; camera) echo 3 ;;
    render|plot) echo 4 ;; app) echo 5 ;; cli) echo 6 ;; *) echo -1 ;;
  esac
}
bad=0
for f in $(find src include -name '*.[ch]' | sort); do
  layer=$(echo "$f" | cut -d/ -f2)
  r=$(rank "$layer")
  [ "$r" -lt 0 ] && { echo "layering: $f: not in a known layer"; bad=1; continue; }
  while IFS= read -r line; do
    inc=$(echo "$line" | sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([a-z]*\)\/.*/\1/p')
    [ -z "$inc" ] && continue
    ri=$(rank "$inc")
    hdr=$(echo "$line" | sed -n 's/.*"\(.*\)".*/\1/p')
    if [ "$ri" -lt 0 ]; then echo "layering: $f includes $hdr of no known layer"; bad=1
    elif [ "$ri" -gt "$r" ]; then echo "layering: $f ($layer) includes $hdr, a higher layer ($inc)"; bad=1
    elif [ "$layer" = physics ] && [ "$inc" != physics ] && [ "$inc" != base ]; then
      echo "layering: $f: the physics core may include only base/ and physics/, not $hdr"; bad=1
    elif [ "$r" -eq 4 ] && [ "$ri" -eq 4 ] && [ "$inc" != "$layer" ]; then
      echo "layering: $f ($layer) includes $hdr: render and plot are siblings"; bad=1
    fi
  done < "$f"
done
[ "$bad" -eq 0 ] && echo "layering: ok ($(find src include -name '*.[ch]' | wc -l) files)"
exit "$bad"
