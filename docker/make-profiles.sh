#!/bin/sh
# make-profiles.sh IN.xml PEERS.xml OUT.xml: writes the container profiles file, the
# repository's deploy/qos/skyarm_profiles.xml with PEERS.xml (an <initialPeersList>) inserted
# into the <builtin> element of the participant profiles the services use,
# skyarm_participant_udp (the loop) and skyarm_participant_recorder (logger, monitor, bridge),
# and every UDPv4 transport sending its announcements to 16 participant ids of each initial peer
# (Fast DDS's default is 4): the ground services share one network namespace, hence one address
# with up to eight participants behind it.
# Everything else (every topic's QoS) stays single-source. Run at image build
# (docker/Dockerfile) and by tests/integration/docker_config_test.py, which checks the result
# parses and has the peers in those two profiles only. Exit 2 naming the file when an input is
# missing or an insertion did not happen (a profile or its <builtin> element changed shape).
set -eu
if [ "$#" -ne 3 ]; then echo "usage: make-profiles.sh IN.xml PEERS.xml OUT.xml" >&2; exit 2; fi
in=$1 peers=$2 out=$3
for f in "$in" "$peers"; do
  [ -f "$f" ] || { echo "make-profiles.sh: $f: no such file" >&2; exit 2; }
done
sed -e "/<participant profile_name=\"skyarm_participant_udp\">/,/<\/participant>/{
/<builtin>/r $peers
}" -e "/<participant profile_name=\"skyarm_participant_recorder\">/,/<\/participant>/{
/<builtin>/r $peers
}" -e "s|<type>UDPv4</type>|&<maxInitialPeersRange>16</maxInitialPeersRange>|" "$in" > "$out"
if [ "$(grep -c '<initialPeersList>' "$out")" -ne 2 ]; then
  echo "make-profiles.sh: $in: no <builtin> in participant profile skyarm_participant_udp or skyarm_participant_recorder" >&2
  exit 2
fi
