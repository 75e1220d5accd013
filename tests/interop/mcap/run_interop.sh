#!/usr/bin/env bash
# Driver of the MCAP interop tests (tests/interop/mcap/CMakeLists.txt).
#   run_interop.sh npm-ci NODE_DIR SRC_DIR
#       copies package.json, package-lock.json and check.mjs to NODE_DIR and runs `npm ci`
#       there (the npm registry is the only network access; the npm cache is preferred).
#   run_interop.sh check NODE_DIR FIXTURE SKYARM closed_none|closed_zstd|partial_zstd
#       FIXTURE writes an MCAP file (partial: without closing it and cut inside the last
#       chunk, like a killed recorder),
#       `SKYARM export` writes its CSVs, `node check.mjs` reads the file independently and
#       compares every value.
#   run_interop.sh recorded NODE_DIR SKYARM FILE.mcap
#       the same comparison for a recording made by the recorder (closed file).
#   run_interop.sh record NODE_DIR SKYARM SRC_ROOT [SECONDS]
#       records a lockstep run of the paper scenario cut to SECONDS (default 1.5) with the real
#       components (`skyarm launch deploy/launch/lockstep.yaml`, its logger records run.mcap) on
#       a DDS domain locked like tests/common/test_domain.h does, then checks it as `recorded`.
# Node.js (>= 18; the machine has 20) must be installed: missing, it is a failure, not a skip.
set -euo pipefail

need_node() {
  if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "run_interop.sh: FAILED: node and npm (Node.js >= 18) are needed for the MCAP interop tests" \
         "and are not on PATH (Debian: apt-get install nodejs npm)" >&2
    exit 1
  fi
  local major
  major="$(node -p 'process.versions.node.split(".")[0]')"
  if [ "$major" -lt 18 ]; then
    echo "run_interop.sh: FAILED: Node.js $(node --version) is too old; >= 18 needed" >&2
    exit 1
  fi
}

action="${1:?usage: run_interop.sh npm-ci|check|recorded ...}"
case "$action" in
  npm-ci)
    node_dir="$2"; src="$3"
    need_node
    mkdir -p "$node_dir"
    cp "$src/package.json" "$src/package-lock.json" "$src/check.mjs" "$node_dir/"
    npm ci --prefix "$node_dir" --prefer-offline --no-audit --no-fund --loglevel=error
    (cd "$node_dir" && node -e 'for (const p of ["@mcap/core", "@foxglove/rosmsg", "@foxglove/rosmsg2-serialization", "fzstd"]) require.resolve(p)')
    echo "npm ci: ok ($node_dir)"
    ;;
  record)
    node_dir="$2"; skyarm="$3"; root="$4"; seconds="${5:-1.5}"
    need_node
    tmp_rec="$(mktemp -d /tmp/skyarm-mcap-record-XXXXXX)"
    launch_pid=""
    cleanup_record() {
      if [ -n "$launch_pid" ] && kill -0 "$launch_pid" 2>/dev/null; then
        kill -TERM -- "-$launch_pid" 2>/dev/null || true
        sleep 2
        kill -KILL -- "-$launch_pid" 2>/dev/null || true
      fi
      rm -rf "$tmp_rec"
    }
    trap cleanup_record EXIT
    # A DDS domain no other test holds: flock on /tmp/skyarm-test-domains/<id>.lock, kept
    # (this shell's fd, inherited by the launch) until everything exits.
    mkdir -p /tmp/skyarm-test-domains && chmod 0777 /tmp/skyarm-test-domains 2>/dev/null || true
    domain=""
    # From an id derived from this shell's pid, not the lowest (tests/common/test_domain.h says why).
    for i in $(seq 0 231); do
      id=$(( ($$ + i) % 232 + 1 ))
      exec {lockfd}<>"/tmp/skyarm-test-domains/$id.lock"
      if flock -n "$lockfd"; then domain="$id"; break; fi
      exec {lockfd}>&-
    done
    [ -n "$domain" ] || { echo "run_interop.sh: no free DDS test domain" >&2; exit 1; }
    sed "s/^duration: .*/duration: $seconds/" "$root/deploy/scenarios/paper.yaml" > "$tmp_rec/short.yaml"
    grep -q "^duration: $seconds" "$tmp_rec/short.yaml" || { echo "run_interop.sh: cannot set the duration" >&2; exit 1; }
    setsid "$skyarm" launch "$root/deploy/launch/lockstep.yaml" --out "$tmp_rec/out" --domain "$domain" \
      --set "scenario=$tmp_rec/short.yaml" > "$tmp_rec/launch.log" 2>&1 &
    launch_pid=$!
    for _ in $(seq 1 240); do
      kill -0 "$launch_pid" 2>/dev/null || break
      sleep 0.5
    done
    if kill -0 "$launch_pid" 2>/dev/null; then
      echo "run_interop.sh: FAILED: the lockstep launch did not end within 120 s" >&2
      tail -30 "$tmp_rec/launch.log" >&2
      exit 1
    fi
    rc=0; wait "$launch_pid" || rc=$?
    launch_pid=""
    if [ "$rc" -ne 0 ] || [ ! -f "$tmp_rec/out/run.mcap" ]; then
      echo "run_interop.sh: FAILED: the lockstep launch exited $rc without a recording" >&2
      tail -30 "$tmp_rec/launch.log" >&2
      exit 1
    fi
    exec {lockfd}>&-
    REQUIRED_TOPICS="skyarm/plant/state,skyarm/plant/status,skyarm/reference/trajectory,skyarm/observer/estimate,skyarm/controller/command,skyarm/controller/status" \
      bash "$0" recorded "$node_dir" "$skyarm" "$tmp_rec/out/run.mcap"
    ;;
  check|recorded)
    node_dir="$2"
    need_node
    if [ ! -f "$node_dir/node_modules/@mcap/core/package.json" ]; then
      echo "run_interop.sh: FAILED: $node_dir/node_modules is missing: run the mcap_interop_npm_ci test first" >&2
      exit 1
    fi
    tmp="$(mktemp -d /tmp/skyarm-mcap-interop-XXXXXX)"
    trap 'rm -rf "$tmp"' EXIT
    if [ "$action" = check ]; then
      fixture="$3"; skyarm="$4"; variant="$5"
      args=(--count 40 --seed 7)
      mode=closed
      export_args=()
      case "$variant" in
        closed_none) ;;
        closed_zstd) args+=(--zstd) ;;
        partial_zstd) args+=(--zstd --no-close); mode=partial; export_args=(--allow-partial) ;;
        *) echo "unknown variant $variant" >&2; exit 2 ;;
      esac
      file="$tmp/fixture.mcap"
      "$fixture" "$file" "${args[@]}" >/dev/null
      # A killed writer may also leave half a chunk: cut the file inside its last chunk too.
      if [ "$mode" = partial ]; then truncate -s -333 "$file"; fi
      required="skyarm/fixture/PlantState,skyarm/fixture/PlantStatus,skyarm/fixture/ControllerStatus,skyarm/fixture/MonitorAlarm"
    else
      skyarm="$3"; file="$4"; mode=closed; export_args=(); required="${REQUIRED_TOPICS:-}"
    fi
    "$skyarm" info "$file"
    "$skyarm" export "$file" --out "$tmp/csv" "${export_args[@]}"
    if [ "$mode" = closed ]; then
      node "$node_dir/check.mjs" "$file" "$tmp/csv" "$mode" --require-topics "$required"
    else
      node "$node_dir/check.mjs" "$file" "$tmp/csv" "$mode"
    fi
    ;;
  *)
    echo "usage: run_interop.sh npm-ci|check|recorded ..." >&2; exit 2 ;;
esac
