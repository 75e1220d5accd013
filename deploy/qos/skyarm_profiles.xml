<?xml version="1.0" encoding="UTF-8"?>
<!--
  SkyArm QoS profiles (Fast DDS 2.9.1). QoS is data: components name these profiles
  (common/runtime/topics.h lists which topic uses which); the only QoS set in code is a
  controller's OWNERSHIP_STRENGTH (option strength overrides the command writers' default 10).

  Timing choices (1 kHz loop, period h = 1 ms):
  - DEADLINE 5 ms = 5 h offered on the loop's topics: state, estimate and command. Timer
    wake-ups on these VMs are ~0.1 ms late at median but a few ms at p99, so 1-2 h would
    report misses the loop never noticed; 5 h stays quiet in a healthy realtime run and still
    bounds controller failover (ownership passes ~one deadline after the owner's last
    command) to about 6 ms. Measured: see the project docs / components report.
  - Only the plant's command reader requests that DEADLINE (ownership hands over on it); the
    other readers check the offered period on their own clock, because Fast DDS 2.9.1 restarts
    a timer on the event thread for every sample a reader with a DEADLINE receives
    (docs/architecture.md, "Deadlines").
  - No liveliness lease on any topic (AUTOMATIC, infinite): a failed controller is detected by
    the command DEADLINE, which is what hands ownership over. A lease (MANUAL_BY_TOPIC, 20 ms,
    until 2026-12-18) only repeated it, at the price of a timer restarted on the event thread
    for every command written and every command received (docs/architecture.md, "Liveliness").
  - Reliable topics use a 10 ms heartbeat (default 3 s) so a lost sample is repaired in
    ~10 ms; lockstep uses 5 ms.
  - Lockstep profiles carry no DEADLINE and no liveliness lease: a lockstep step has no
    wall-clock period, so a slow machine must not read as a failure.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>skyarm_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
      <!-- The recorders' (logger, monitor, bridge): 4 MiB receive buffers instead of the
           kernel's 208 KiB, about a second of the loop's traffic, so a recorder that is not
           scheduled for a while (in a container, behind the loop's realtime threads) finds its
           samples queued, not dropped. Not for the loop's own participants: there a queue is
           latency, and a late sample is worth less than the next one. The kernel caps it at
           net.core.rmem_max. -->
      <transport_descriptor>
        <transport_id>skyarm_udpv4_recorder</transport_id>
        <type>UDPv4</type>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- Default: Fast DDS's builtin transports (shared memory + UDPv4), one host. -->
    <participant profile_name="skyarm_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <!-- A vanished peer is dropped after 5 s (default 20 s); announced every 1 s. -->
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- UDPv4 only: containers (shared memory across containers moves no data unless they
         share IPC and the host id), network namespaces, and latency injection. -->
    <participant profile_name="skyarm_participant_udp">
      <rtps>
        <userTransports>
          <transport_id>skyarm_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <!-- A vanished peer is dropped after 5 s (default 20 s); announced every 1 s. -->
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- A recorder: UDPv4 only, with the large receive buffers above. -->
    <participant profile_name="skyarm_participant_recorder">
      <rtps>
        <userTransports>
          <transport_id>skyarm_udpv4_recorder</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- The loop's periodic data (state, estimate) at 1 kHz: best-effort, keep-last 1, DEADLINE 5 ms. -->
    <data_writer profile_name="periodic_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
    </data_writer>
    <!-- Its reader: the newest sample only. No requested DEADLINE: the reader counts a miss for
         each 5 ms offered period between two arrivals on its own clock
         (common/runtime/participant.h, arrival_deadline_ns). A requested DEADLINE costs a timer
         cancel + restart on the event thread per received sample in Fast DDS 2.9.1; without
         them on the non-command readers the loop's processes used 10-20 % less CPU
         (bench/RESULTS.md, "Demo CPU"). Only the plant's command reader requests one:
         EXCLUSIVE ownership hands the stream over on the owner's missed deadline. -->
    <data_reader profile_name="periodic_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <!-- Realtime command: periodic + EXCLUSIVE ownership (strength set per controller process by its strength option). Ownership passes about one DEADLINE after the owner stops. -->
    <data_writer profile_name="command_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <ownershipStrength><value>10</value></ownershipStrength>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
    </data_writer>
    <!-- The plant's command reader: KEEP_LAST 1 (EXCLUSIVE + KEEP_ALL can mix strengths, upstream #5182). -->
    <data_reader profile_name="command_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>5000000</nanosec></period></deadline>
        <ownership><kind>EXCLUSIVE</kind></ownership>
      </qos>
    </data_reader>
    <!-- The guarantee monitor's realtime readers (components/monitor): no requested DEADLINE
         (the monitor decides misses on its own clock from arrival and publish times,
         docs/monitor.md) and data-sharing OFF: it would make the reader read
         from the writer's keep-last-1 pool and lose the samples the writer overwrites first.
         The monitor's loop takes what the history holds at least once per deadline period,
         each sample stamped with its reception time by Fast DDS: KEEP_ALL up to 2000 samples
         (2 s of a 1 kHz topic if the monitor stalled), and a sample that does not fit is
         rejected and counted, not silently replaced. The monitor reads the controller's
         per-step status (telemetry_writer) with it too: on a data-sharing reader each status
         woke a listener thread of its own, 1000 times a second (bench/RESULTS.md, "Demo CPU"). -->
    <data_reader profile_name="monitor_periodic_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>2000</max_samples><max_instances>1</max_instances><max_samples_per_instance>2000</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- Commands: EXCLUSIVE like the writers (a SHARED reader would not match), so the monitor
         sees the owner only; KEEP_LAST 1 (upstream #5182). No DEADLINE, unlike the plant's
         command reader (its per-sample timer was 40 % of the monitor's CPU): without one, Fast
         DDS would keep a killed owner's ownership until its lease ends, so the monitor
         re-creates this reader when the plant's states show another owner
         (common/supervision/owner_follow.h). -->
    <data_reader profile_name="monitor_command_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- Status, contracts, sim control and the reference's trajectory segments: reliable,
         transient-local (late joiners see the latest), keep-last 8, 10 ms heartbeat. -->
    <data_writer profile_name="status_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <!-- Data-sharing off: an event written once (a status change, a switch request, an
             alarm, a configuration) goes over a transport, where a writer that matches a reader
             late sends it a heartbeat and repairs what it lacks. Fast DDS 2.9.1 does not for a
             data-sharing reader: one that matched the writer (and read its empty pool) before
             the write, matched by the writer only after it, is told of the sample by the next
             write alone (docs/decisions.md). -->
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <!-- Its reader. -->
    <data_reader profile_name="status_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <!-- Run-time requests (skyarm/controller/switch): reliable but VOLATILE, so a controller
         started later never acts on an old request. -->
    <data_writer profile_name="request_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>  <!-- see status_writer -->
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="request_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <!-- Monitor alarms (skyarm/monitor/alarm): reliable, transient-local, so a late-joining
         tool still reads the recent alarms. -->
    <data_writer profile_name="alarm_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>  <!-- see status_writer -->
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="alarm_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <!-- The effective configuration (skyarm/config/effective): one sample per process, written
         at start; reliable and transient-local so a process started later gets every other's.
         The writer keeps 16: a process writes one, but `skyarm play` sends every recorded
         process's through one writer. The reader keeps 64 because the topic has no key: every
         writer's sample is in one history, and several processes answer a new reader at once. -->
    <data_writer profile_name="config_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>  <!-- see status_writer -->
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <data_reader profile_name="config_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <!-- Per-step telemetry at 1 kHz, read by the monitor and the recorders but not by the loop:
         the controller's status and the plant's truth. Best-effort, keep-last 1 and no
         DEADLINE: Fast DDS 2.9.1 restarts a timer on the event thread for every sample a
         deadline writer writes, and the monitor times these topics on its own clock. -->
    <data_writer profile_name="telemetry_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
    </data_writer>
    <!-- Its reader. -->
    <data_reader profile_name="telemetry_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <!-- A recorder of a realtime topic (logger, topic echo/hz): best-effort, deep history, no deadline; matches any non-exclusive writer above. -->
    <data_reader profile_name="recorder_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <!-- Data-sharing (on by default in 2.9 for bounded types on one host) would make this
             reader read from the writer's keep-last-1 pool, losing every sample the writer
             overwrites before the recorder looks: OFF gives it its own deep history.
             Measured: 2-3 % of states lost with it, none without. -->
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- A recorder of realtime commands: EXCLUSIVE like the writer (ownership kinds must match), so it sees what the owner sends. -->
    <data_reader profile_name="recorder_command_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <!-- Data-sharing (on by default in 2.9 for bounded types on one host) would make this
             reader read from the writer's keep-last-1 pool, losing every sample the writer
             overwrites before the recorder looks: OFF gives it its own deep history.
             Measured: 2-3 % of states lost with it, none without. -->
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- Lockstep (every topic but status): reliable, KEEP_ALL bounded to 4096 samples, transient-local, 5 ms heartbeat, no deadline, no liveliness lease. A full history blocks write() until readers acknowledge (up to 1 s, then write() fails and the component retries): lossless back-pressure, wanted in lockstep. -->
    <data_writer profile_name="lockstep_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>1</max_instances><max_samples_per_instance>4096</max_samples_per_instance><allocated_samples>256</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec><nanosec>0</nanosec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <!-- Its reader: KEEP_ALL bounded; a full reader history refuses samples, which the writer then resends (no loss). -->
    <data_reader profile_name="lockstep_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>1</max_instances><max_samples_per_instance>4096</max_samples_per_instance><allocated_samples>256</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <!-- Lockstep command: lockstep + EXCLUSIVE ownership. -->
    <data_writer profile_name="lockstep_command_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>1</max_instances><max_samples_per_instance>4096</max_samples_per_instance><allocated_samples>256</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec><nanosec>0</nanosec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
        <ownershipStrength><value>10</value></ownershipStrength>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod></times>
    </data_writer>
    <!-- The plant's lockstep command reader: KEEP_LAST 1 (#5182); one command is outstanding per step, so nothing is overwritten. -->
    <data_reader profile_name="lockstep_command_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
      </qos>
    </data_reader>
    <!-- A recorder of every lockstep command. -->
    <data_reader profile_name="lockstep_recorder_command_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos><max_samples>4096</max_samples><max_instances>1</max_instances><max_samples_per_instance>4096</max_samples_per_instance><allocated_samples>256</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <ownership><kind>EXCLUSIVE</kind></ownership>
      </qos>
    </data_reader>
  </profiles>
</dds>
