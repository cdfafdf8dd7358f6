#!/usr/bin/env bash
# smcplan against the MILP peer (HiGHS, one thread) on team instances, side
# by side: each pair runs back to back, one process at a time, so both see
# the same machine load. One line per instance: both times, both horizons,
# the ratio MILP / smcplan.
#
#   benches/teams_vs_milp.sh [--timeout S] [--peers DIR] [INSTANCE...]
#
# INSTANCE is FAMILY:N with FAMILY cross, warehouse or fig1-team (default:
# cross:2..8, fig1-team:2,4,6,8, warehouse:2,4,8,12,16). PEERS_DIR defaults
# to ../shared/peers (its README sets up .venv with highspy).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
peers=$here/../shared/peers
timeout=300
instances=()
while [ $# -gt 0 ]; do
    case $1 in
        --timeout) timeout=$2; shift 2 ;;
        --peers) peers=$2; shift 2 ;;
        *) instances+=("$1"); shift ;;
    esac
done
if [ ${#instances[@]} -eq 0 ]; then
    for n in 2 3 4 5 6 7 8; do instances+=("cross:$n"); done
    for n in 2 4 6 8; do instances+=("fig1-team:$n"); done
    for n in 2 4 8 12 16; do instances+=("warehouse:$n"); done
fi
py=$peers/.venv/bin/python
[ -x "$py" ] || { echo "error: $py missing; set up the peer's venv (see $peers/README.md)" >&2; exit 2; }
cargo build --release --quiet --manifest-path "$here/Cargo.toml" --bin smcplan --example variant
smc=$here/target/release/smcplan
variant=$here/target/release/examples/variant
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
field() { sed -n "s/.*\"$1\":\"\{0,1\}\([0-9.eE+a-z-]*\).*/\1/p" | head -1; }

# The peer's JSON shape of a generated reach world (starts, goal regions).
peer_json() {
    "$py" - "$1" <<'PY'
import json, re, sys, tomllib
w = tomllib.load(open(sys.argv[1], "rb"))
goal = dict(re.findall(r"F \((r\d+) in (\w+)\)", w["mission"]["formula"]))
r0 = w["robot"][0]
print(json.dumps({
    "name": "generated", "workspace": w["workspace"]["bounds"],
    "obstacles": {o["name"]: o["box"] for o in w.get("obstacle", [])},
    "regions": {r["name"]: r["box"] for r in w.get("region", [])},
    "robots_by_count": {"starts": [r["start"] for r in w["robot"]],
                        "goals": [r["start"] for r in w["robot"]],
                        "goal_regions": [goal[r["name"]] for r in w["robot"]]},
    "dt": r0["dynamics"]["dt"], "u_max": r0["u_max"], "x_max": r0["x_max"],
    "epsilon": w["mission"]["epsilon"]}))
PY
}

printf '%-16s %9s %4s %9s %4s %8s\n' instance smcplan L milp L ratio
for inst in "${instances[@]}"; do
    family=${inst%%:*} n=${inst##*:}
    toml=$work/$family-$n.toml
    case $family in
        cross) "$variant" cross "$n" 2 > "$toml"; milp=(--world cross --spec reach) ;;
        fig1-team) "$variant" team "$n" 2 > "$toml"; milp=(--world fig1 --spec psi3) ;;
        warehouse) "$variant" warehouse "$n" 2 > "$toml"; peer_json "$toml" > "$work/w.json"
                   milp=(--world "$work/w.json" --spec reach) ;;
        *) echo "error: unknown family $family (cross, fig1-team, warehouse)" >&2; exit 2 ;;
    esac
    s=$("$smc" bench "$toml" --repeat 1 --timeout "$timeout" --json 2>/dev/null || true)
    m=$("$py" "$peers/milp_highs.py" "${milp[@]}" --N "$n" --order 2 --threads 1 \
        --timeout "$timeout" --no-traj 2>/dev/null || true)
    st=$(echo "$s" | field total_seconds) sl=$(echo "$s" | field horizon)
    sstat=$(echo "$s" | field status) mstat=$(echo "$m" | field status)
    ms=$(echo "$m" | field wall_s_total) ml=$(echo "$m" | field horizon)
    [ "$sstat" = sat ] || st="$sstat"
    [ "$mstat" = optimal ] || [ "$mstat" = feasible ] || ms="${mstat:-error}"
    ratio=$(awk -v a="$ms" -v b="$st" 'BEGIN{ if (a+0 > 0 && b+0 > 0) printf "%.1fx", a/b; else print "-" }')
    num() { awk -v x="$1" 'BEGIN{ if (x ~ /^[0-9.eE+-]+$/) printf "%.3f", x; else print x }'; }
    printf '%-16s %9s %4s %9s %4s %8s\n' "$family N=$n" "$(num "$st")" "${sl:--}" "$(num "$ms")" "${ml:--}" "$ratio"
done
