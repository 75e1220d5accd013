#!/usr/bin/env bash
# Driver of the bridge e2e test (tests/interop/bridge/CMakeLists.txt).
#   run_bridge.sh npm-ci NODE_DIR SRC_DIR
#       copies package.json, package-lock.json and client.mjs to NODE_DIR and runs `npm ci`.
#   run_bridge.sh run NODE_DIR BIN_DIR SRC_ROOT [SECONDS]
#       on a DDS domain locked like tests/common/test_domain.h does:
#       1. starts the bridge (--port 0, a small --max-client-buffer so the slow client is
#          dropped for quickly);
#       2. starts `node client.mjs run` (the real client plus the misbehaving ones) and
#          slow_client.py (a client with a small socket receive buffer that stops reading);
#       3. runs the lockstep loop of the paper scenario cut to SECONDS (default 3) with
#          `skyarm launch deploy/launch/lockstep.yaml`, whose logger records run.mcap;
#       4. stops the client, which checks what it received against run.mcap;
#       5. `node client.mjs relay` while `skyarm play run.mcap` republishes the recording: the
#          bridge relays it byte for byte;
#       6. stops the bridge (SIGTERM, exit 0) and checks its log: the non-HTTP client, the
#          invalid JSON, the mid-frame disconnect and the slow client each got their line,
#          the slow client's messages were dropped and counted, and the main client was
#          served throughout (checked by the client).
#   run_bridge.sh secured NODE_DIR BIN_DIR SRC_ROOT [SECONDS]
#       DDS Security (`skyarm keystore create`, SKYARM_SECURITY for every process, the bridge
#       included: its identity may only subscribe): the secured realtime loop (plant,
#       reference, observer, controller) flies SECONDS, and `node client.mjs live` must get
#       the plant's states through the secured bridge, decoded. (A secured lockstep loop of seven secured participants failed to
#       authenticate or to tear down within the time on the loaded test machine, the known
#       limit of README "Known limits".)
set -euo pipefail

need_node() {
  if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "run_bridge.sh: FAILED: node and npm (Node.js >= 18) are needed and are not on PATH" \
         "(Debian: apt-get install nodejs npm)" >&2
    exit 1
  fi
}

action="${1:?usage: run_bridge.sh npm-ci|run ...}"
case "$action" in
  npm-ci)
    node_dir="$2"; src="$3"
    need_node
    mkdir -p "$node_dir"
    cp "$src/package.json" "$src/package-lock.json" "$src/client.mjs" "$node_dir/"
    npm ci --prefix "$node_dir" --prefer-offline --no-audit --no-fund --loglevel=error
    (cd "$node_dir" && node -e 'for (const p of ["@foxglove/ws-protocol", "ws", "@mcap/core", "@foxglove/rosmsg", "@foxglove/rosmsg2-serialization"]) require.resolve(p)')
    echo "npm ci: ok ($node_dir)"
    ;;
  run|secured)
    node_dir="$2"; bin="$3"; root="$4"; seconds="${5:-3}"
    need_node
    [ -f "$node_dir/node_modules/@foxglove/ws-protocol/package.json" ] || {
      echo "run_bridge.sh: FAILED: $node_dir/node_modules is missing: run bridge_e2e_npm_ci first" >&2; exit 1; }
    cp "$root/tests/interop/bridge/client.mjs" "$node_dir/client.mjs"
    tmp="$(mktemp -d /tmp/skyarm-bridge-e2e-XXXXXX)"
    pids=()
    cleanup() {
      for p in "${pids[@]}"; do
        if kill -0 "$p" 2>/dev/null; then kill -TERM -- "-$p" 2>/dev/null || kill -TERM "$p" 2>/dev/null || true; fi
      done
      sleep 1
      for p in "${pids[@]}"; do kill -KILL -- "-$p" 2>/dev/null || true; done
      if [ "${KEEP_TMP:-0}" = 1 ]; then echo "kept $tmp"; else rm -rf "$tmp"; fi
    }
    trap cleanup EXIT
    mkdir -p /tmp/skyarm-test-domains && chmod 0777 /tmp/skyarm-test-domains 2>/dev/null || true
    domain=""
    for i in $(seq 0 231); do
      id=$(( ($$ + i) % 232 + 1 ))
      exec {lockfd}<>"/tmp/skyarm-test-domains/$id.lock"
      if flock -n "$lockfd"; then domain="$id"; break; fi
      exec {lockfd}>&-
    done
    [ -n "$domain" ] || { echo "run_bridge.sh: no free DDS test domain" >&2; exit 1; }
    echo "domain $domain, work dir $tmp"
    phase=run
    if [ "$action" = secured ]; then
      phase=live
      "$bin/skyarm" keystore create "$tmp/keystore" --days 2 > "$tmp/keystore.log" 2>&1 || {
        echo "run_bridge.sh: FAILED: skyarm keystore create" >&2; cat "$tmp/keystore.log" >&2; exit 1; }
      export SKYARM_SECURITY="$tmp/keystore"
    fi

    # 1. The bridge. The recorded run relays every sample (--relay-rate 0): the checks then cover
    # every state, and the slow client gets the full volume; the secured run relays the
    # per-step topics at the default 100 Hz (every tenth sample, filtered by the writers).
    relay=()
    [ "$action" = run ] && relay=(--relay-rate 0)
    setsid "$bin/bridge" --domain "$domain" --port 0 --max-client-buffer 65536 "${relay[@]}" \
      --participant-profile skyarm_participant_udp > "$tmp/bridge.log" 2>&1 &
    bridge_pid=$!; pids+=("$bridge_pid")
    port=""
    for _ in $(seq 1 200); do
      port="$(sed -n 's/.*serving foxglove.websocket.v1 on ws:\/\/127.0.0.1:\([0-9]*\).*/\1/p' "$tmp/bridge.log" | head -1)"
      [ -n "$port" ] && break
      kill -0 "$bridge_pid" 2>/dev/null || break
      sleep 0.1
    done
    [ -n "$port" ] || { echo "run_bridge.sh: FAILED: the bridge did not start" >&2; cat "$tmp/bridge.log" >&2; exit 1; }
    url="ws://127.0.0.1:$port"
    echo "bridge on $url"

    # 2. The client.
    setsid node "$node_dir/client.mjs" "$phase" --url "$url" --stop "$tmp/stop" --mcap "$tmp/out/run.mcap" \
      --link-length 0.15 --layout "$root/deploy/foxglove/skyarm.json" > "$tmp/client.log" 2>&1 &
    client_pid=$!; pids+=("$client_pid")
    for _ in $(seq 1 300); do
      grep -q "client: ready" "$tmp/client.log" && break
      kill -0 "$client_pid" 2>/dev/null || break
      sleep 0.1
    done
    grep -q "client: ready" "$tmp/client.log" || {
      echo "run_bridge.sh: FAILED: the client did not get ready" >&2; cat "$tmp/client.log" "$tmp/bridge.log" >&2; exit 1; }

    if [ "$action" = run ]; then
      # 2'. A slow client with a small socket receive buffer that stops reading once the run's
      # state is advertised: the bridge must drop for it and say so (step 6).
      setsid /usr/bin/python3 "$root/tests/interop/bridge/slow_client.py" "$url" "$tmp/stop_slow" \
        > "$tmp/slow_client.log" 2>&1 &
      pids+=("$!")
    fi

    if [ "$action" = secured ]; then
      # 3'. The secured realtime loop (plant, reference, observer, PT-AFTSMC controller) for
      # SECONDS: five secured participants with the bridge.
      printf 'plant:\n  min_state_readers: 1\n' > "$tmp/plant.yaml"
      common=(--domain "$domain" --log-level info)
      # Secured peers started together on a loaded machine sometimes never authenticate each
      # other (README "Known limits": start them again): up to 3 attempts, 45 s each.
      prc=1
      for attempt in 1 2 3; do
        loop_pids=()
        for c in reference observer controller; do
          setsid "$bin/$c" "${common[@]}" --startup-timeout 45 > "$tmp/$c.$attempt.log" 2>&1 &
          loop_pids+=("$!"); pids+=("$!")
        done
        prc=0
        timeout 150 "$bin/plant" "${common[@]}" --startup-timeout 45 --config "$tmp/plant.yaml" --duration "$seconds" \
          > "$tmp/plant.$attempt.log" 2>&1 || prc=$?
        for p in "${loop_pids[@]}"; do kill -TERM -- "-$p" 2>/dev/null || true; done
        for p in "${loop_pids[@]}"; do wait "$p" 2>/dev/null || true; done
        [ "$prc" -eq 0 ] && break
        echo "secured loop, attempt $attempt: the plant exited $prc: $(grep -m1 error "$tmp/plant.$attempt.log" || true)"
      done
      [ "$prc" -eq 0 ] || { echo "run_bridge.sh: FAILED: the secured plant exited $prc three times" >&2; tail -20 "$tmp/plant.3.log" >&2; exit 1; }
      sleep 1
      touch "$tmp/stop"
      crc=0; wait "$client_pid" || crc=$?
      cat "$tmp/client.log"
      kill -TERM "$bridge_pid"
      brc=0; wait "$bridge_pid" || brc=$?
      tail -3 "$tmp/bridge.log"
      [ "$crc" -eq 0 ] || { echo "run_bridge.sh: FAILED: the client's checks failed (exit $crc)" >&2; tail -30 "$tmp/bridge.log" >&2; exit 1; }
      [ "$brc" -eq 0 ] || { echo "run_bridge.sh: FAILED: the secured bridge exited $brc" >&2; exit 1; }
      exec {lockfd}>&-
      echo "bridge e2e (secured): OK"
      exit 0
    fi

    # 3. The recorded lockstep run.
    sed "s/^duration: .*/duration: $seconds/" "$root/deploy/scenarios/paper.yaml" > "$tmp/short.yaml"
    grep -q "^duration: $seconds" "$tmp/short.yaml" || { echo "run_bridge.sh: cannot set the duration" >&2; exit 1; }
    rc=0
    timeout 150 "$bin/skyarm" launch "$root/deploy/launch/lockstep.yaml" --out "$tmp/out" --domain "$domain" \
      --set "scenario=$tmp/short.yaml" > "$tmp/launch.log" 2>&1 || rc=$?
    if [ "$rc" -ne 0 ] || [ ! -f "$tmp/out/run.mcap" ]; then
      echo "run_bridge.sh: FAILED: the lockstep launch exited $rc without a recording" >&2
      tail -30 "$tmp/launch.log" >&2
      exit 1
    fi

    # 4. The client's checks (after the writers left: the state channel is unadvertised).
    sleep 1.5
    touch "$tmp/stop"
    crc=0; wait "$client_pid" || crc=$?
    cat "$tmp/client.log"
    [ "$crc" -eq 0 ] || { echo "run_bridge.sh: FAILED: the client's checks failed (exit $crc)" >&2; tail -40 "$tmp/bridge.log" >&2; exit 1; }

    # 5. skyarm play feeds the bridge.
    rm -f "$tmp/stop"
    setsid node "$node_dir/client.mjs" relay --url "$url" --stop "$tmp/stop" --mcap "$tmp/out/run.mcap" \
      > "$tmp/play_client.log" 2>&1 &
    play_client=$!; pids+=("$play_client")
    for _ in $(seq 1 300); do
      grep -q "client: ready" "$tmp/play_client.log" && break
      sleep 0.1
    done
    prc=0
    timeout 120 "$bin/skyarm" play "$tmp/out/run.mcap" --domain "$domain" --rate 4 \
      --topics skyarm/plant/state,skyarm/reference/trajectory > "$tmp/play.log" 2>&1 || prc=$?
    [ "$prc" -eq 0 ] || { echo "run_bridge.sh: FAILED: skyarm play exited $prc" >&2; cat "$tmp/play.log" >&2; exit 1; }
    sleep 1
    touch "$tmp/stop"
    crc=0; wait "$play_client" || crc=$?
    cat "$tmp/play_client.log"
    [ "$crc" -eq 0 ] || { echo "run_bridge.sh: FAILED: the play client's checks failed (exit $crc)" >&2; exit 1; }

    # 6. The bridge's log.
    touch "$tmp/stop_slow"
    cat "$tmp/slow_client.log"
    kill -TERM "$bridge_pid"
    brc=0; wait "$bridge_pid" || brc=$?
    echo "---- bridge log (last lines)"; tail -12 "$tmp/bridge.log"
    [ "$brc" -eq 0 ] || { echo "run_bridge.sh: FAILED: the bridge exited $brc on SIGTERM" >&2; exit 1; }
    bad=0
    expect() {
      if ! grep -Eq "$1" "$tmp/bridge.log"; then echo "run_bridge.sh: FAILED: no bridge log line for $2 (/$1/)" >&2; bad=1; fi
    }
    expect "connection failed before or during the WebSocket handshake" "the client that sent no HTTP"
    expect "invalid JSON" "the invalid JSON"
    expect "unknown channel 999" "the unknown channel"
    expect "binary client messages are not supported" "the binary frame"
    expect "disconnected abnormally" "the mid-frame disconnect"
    expect "is too slow" "the slow client"
    expect "dropped for slow clients [1-9][0-9]*" "the drop count in the summary"
    [ "$bad" -eq 0 ] || { cat "$tmp/bridge.log" >&2; exit 1; }
    grep -o "dropped for slow clients [0-9]*" "$tmp/bridge.log" | tail -1
    exec {lockfd}>&-
    echo "bridge e2e: OK"
    ;;
  *)
    echo "usage: run_bridge.sh npm-ci|run ..." >&2; exit 2 ;;
esac
