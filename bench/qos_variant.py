#!/usr/bin/python3
"""Writes a transport variant of the SkyArm Fast DDS profiles for bench/loop_latency.sh.

    qos_variant.py IN.xml OUT.xml VARIANT

VARIANT:
  default  the shipped profiles unchanged: Fast DDS builtin transports (shared memory + UDPv4)
           and data-sharing AUTO (on for SkyArm's bounded types between processes of one host)
  shm      shared-memory transport only (skyarm_participant uses an SHM descriptor, builtin
           transports off), data-sharing OFF on every endpoint profile
  udp      UDPv4 only (use participant profile skyarm_participant_udp), data-sharing OFF
  recorder_datasharing
           for bench/recorder_bench.sh: the recorder's readers with data-sharing AUTOMATIC, and
           the realtime periodic and command writers keep 64 samples (their data-sharing pool:
           a keep-last-1 pool loses what the writer overwrites before the recorder looks)
  no_deadline
           for bench/demo_cpu.sh: no DEADLINE on any endpoint (writers and readers). Not a
           working configuration: the plant's command reader needs its deadline for failover
           (EXCLUSIVE ownership passes on the owner's missed deadline), and every deadline-miss
           count reads 0. It measures what Fast DDS 2.9.1's deadline timers cost: each write
           and each received sample on an endpoint with a DEADLINE cancels and restarts a timer
           on the participant's event thread (a mutex, a condition-variable signal, a wake-up).
  command_deadline_only
           the same, except the command topic's writers and readers keep theirs (what failover
           needs); the other readers and writers lose their DEADLINE.
  reader_deadlines
           the profiles before the readers checked deadlines on arrival: periodic_reader,
           reference_reader, monitor_periodic_reader and monitor_reference_reader request
           DEADLINE 5 ms (Fast DDS's timer per received sample) again
Only the transport, data-sharing, (recorder_datasharing) writer depth and (the deadline
variants) DEADLINE settings change; every other QoS stays as shipped.
"""
import sys
import xml.etree.ElementTree as ET

NS = "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"


def q(tag):
    return "{%s}%s" % (NS, tag)


def sub(parent, tag, text=None):
    child = ET.SubElement(parent, q(tag))
    if text is not None:
        child.text = text
    return child


def data_sharing_off(profiles):
    for kind in ("data_writer", "data_reader"):
        for endpoint in profiles.findall(q(kind)):
            qos = endpoint.find(q("qos"))
            if qos is None:
                qos = sub(endpoint, "qos")
            for old in qos.findall(q("data_sharing")):
                qos.remove(old)
            sub(sub(qos, "data_sharing"), "kind", "OFF")


def recorder_datasharing(profiles):
    def profile(kind, name):
        for endpoint in profiles.findall(q(kind)):
            if endpoint.get("profile_name") == name:
                return endpoint
        sys.exit("qos_variant.py: no %s profile '%s'" % (kind, name))

    for name in ("recorder_reader", "recorder_command_reader"):
        profile("data_reader", name).find(q("qos")).find(q("data_sharing")).find(q("kind")).text = "AUTOMATIC"
    for name in ("periodic_writer", "command_writer"):
        profile("data_writer", name).find(q("topic")).find(q("historyQos")).find(q("depth")).text = "64"


def drop_deadlines(profiles, keep=()):
    """Removes <deadline> from every endpoint profile whose name is not in keep."""
    removed = 0
    for kind in ("data_writer", "data_reader"):
        for endpoint in profiles.findall(q(kind)):
            qos = endpoint.find(q("qos"))
            if qos is None or endpoint.get("profile_name") in keep:
                continue
            for old in qos.findall(q("deadline")):
                qos.remove(old)
                removed += 1
    if removed == 0:
        sys.exit("qos_variant.py: no endpoint profile has a <deadline> to remove")


def add_reader_deadlines(profiles, names, period_ns=5000000):
    """Gives each named reader profile a requested DEADLINE of period_ns."""
    found = set()
    for endpoint in profiles.findall(q("data_reader")):
        name = endpoint.get("profile_name")
        if name not in names:
            continue
        found.add(name)
        qos = endpoint.find(q("qos"))
        if qos is None:
            qos = sub(endpoint, "qos")
        for old in qos.findall(q("deadline")):
            qos.remove(old)
        period = sub(sub(qos, "deadline"), "period")
        sub(period, "sec", "0")
        sub(period, "nanosec", str(period_ns))
    missing = set(names) - found
    if missing:
        sys.exit("qos_variant.py: no data_reader profile %s" % ", ".join(sorted(missing)))


def shm_only(profiles):
    descriptors = profiles.find(q("transport_descriptors"))
    if descriptors is None:
        descriptors = ET.Element(q("transport_descriptors"))
        profiles.insert(0, descriptors)
    d = sub(descriptors, "transport_descriptor")
    sub(d, "transport_id", "skyarm_shm")
    sub(d, "type", "SHM")
    for participant in profiles.findall(q("participant")):
        if participant.get("profile_name") != "skyarm_participant":
            continue
        rtps = participant.find(q("rtps"))
        user = ET.Element(q("userTransports"))
        sub(user, "transport_id", "skyarm_shm")
        builtin = ET.Element(q("useBuiltinTransports"))
        builtin.text = "false"
        rtps.insert(0, builtin)
        rtps.insert(0, user)
        return
    sys.exit("qos_variant.py: no participant profile 'skyarm_participant'")


def main():
    variants = ("default", "shm", "udp", "recorder_datasharing", "no_deadline", "command_deadline_only",
                "reader_deadlines")
    if len(sys.argv) != 4 or sys.argv[3] not in variants:
        sys.exit(__doc__)
    ET.register_namespace("", NS)
    tree = ET.parse(sys.argv[1])
    profiles = tree.getroot().find(q("profiles"))
    if profiles is None:
        sys.exit("qos_variant.py: %s has no <profiles>" % sys.argv[1])
    variant = sys.argv[3]
    if variant in ("shm", "udp"):
        data_sharing_off(profiles)
    if variant == "shm":
        shm_only(profiles)
    if variant == "recorder_datasharing":
        recorder_datasharing(profiles)
    if variant == "no_deadline":
        drop_deadlines(profiles)
    if variant == "command_deadline_only":
        drop_deadlines(profiles, keep=("command_writer", "command_reader", "monitor_command_reader"))
    if variant == "reader_deadlines":
        add_reader_deadlines(profiles, ("periodic_reader", "reference_reader", "monitor_periodic_reader",
                                        "monitor_reference_reader"))
    tree.write(sys.argv[2], xml_declaration=True, encoding="UTF-8")


if __name__ == "__main__":
    main()
