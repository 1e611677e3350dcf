<?xml version="1.0" encoding="UTF-8" ?>
<!--
  skyswarm's QoS: the one profile file every process loads (SWARM_QOS_FILE, else share/skyswarm/qos/ next to the
  binary, where the build and cmake --install copy this file).

  Participant profiles (the transport), chosen with SWARM_QOS_PROFILE or the processes' flag:
    localhost  the embedded default and every test: shared memory plus UDP on 127.0.0.1 only. Discovery is
               unicast to 127.0.0.1 (initial peers, metatraffic unicast); no multicast socket is opened and
               nothing leaves the host. User data goes over shared memory where both ends are on the host and
               over UDP on 127.0.0.1 otherwise (the whitelist confines the default unicast locators).
    network    separate hosts and containers: the built-in UDP transport with multicast discovery. Restrict it
               to one interface by adding an interfaceWhiteList to a copy of this file.

  Endpoint profiles are named after their topic ("swarm/path"), one data_writer and one data_reader each, so
  the code picks QoS by topic name and never sets QoS fields by hand. What lockstep depends on (clock, ground
  truth, scans, commands, paths, trajectories, priorities) is RELIABLE: a lost sample would stall or fork the
  run. Ground truth is KEEP_LAST 1 per key and lidar KEEP_LAST 4, so a reliable writer never blocks on a slow
  reader.
  Pose, path and trajectory keep the last 4 per key: in lockstep an agent uses exactly the version the clock
  lists, and a peer one tick ahead has already written the next one; a deeper history keeps the listed sample
  deliverable (repaired, if need be) until it has arrived.

  Every sample a lockstep barrier waits for must reach a reader that matched after it was written: on a loaded
  host two agents' endpoints can match seconds after the first pose went out, and nothing newer comes while
  everyone waits for it. So pose and ground truth are TRANSIENT_LOCAL like the plan topics (a late reader gets
  the writer's last samples per key); the clock, scans and commands are matched before an agent joins.

  Memory: every IDL type is bounded (idl/common.idl), so every history is PREALLOCATED: each buffer has the
  type's largest serialized size, and a reader refuses a sample (or a fragmented sample's announced size)
  larger than that before it allocates anything. (Fast DDS 2.9 picks PREALLOCATED by itself for a type that
  says it is bounded, but fastddsgen 2.3 says so of no type with an enum member: clock, ground truth, command,
  priority, status. So the profiles ask for it.)

  Resource limits: the history per instance (max_samples_per_instance) is the profile's. The instance count is
  the scenario's agent count, which only the process knows: skyswarm's processes set max_instances to it (plus
  the world's key), and max_samples to that many instances' histories plus 256 samples that a reliable reader
  may hold while it waits for repairs (common/dds/resource_limits.cpp). The 256 written here hold for
  a tool that loads this file without a scenario; Fast DDS's own default of 10 instances refused the 11th
  vehicle's key on every keyed topic.

  Writer durability: every reliable writer is TRANSIENT_LOCAL, also on the streams whose readers are VOLATILE
  (clock, lidar, control: a VOLATILE reader gets no old samples from it). A VOLATILE writer of Fast DDS 2.9.1
  drops each sample once every reader has acknowledged it, so its history never fills and KEEP_LAST never
  replaces anything; a sample that missed that notice (one written while the readers were still matching)
  stays for good, and the writer sends, with every heartbeat, a GAP from it to the newest sample, which each
  reader walks one sequence number at a time. Over a mission that grew to milliseconds per tick in every agent:
  circle-8 in lockstep took 52-60 s of wall time with VOLATILE writers and takes 34 s without them.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>skyswarm_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <!-- initial peers probe this many participant ids per address: world + launcher + spy + 64 agents -->
        <maxInitialPeersRange>80</maxInitialPeersRange>
        <!-- bursts of best-effort samples (a recording played back) overflowed the default 208 kB (the kernel caps
             it at net.core.rmem_max) -->
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>skyswarm_shm</transport_id>
        <type>SHM</type>
        <!-- a scan is ~100 kB; keep several in flight per participant -->
        <segment_size>4194304</segment_size>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="localhost">
      <rtps>
        <userTransports>
          <transport_id>skyswarm_shm</transport_id>
          <transport_id>skyswarm_loopback_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- Tools that watch a mission (the launcher's progress display, spies): loopback UDP without shared
         memory, so that a tool killed with SIGKILL leaves no segment behind. -->
    <participant profile_name="localhost-udp">
      <rtps>
        <userTransports>
          <transport_id>skyswarm_loopback_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="network">
      <rtps>
        <useBuiltinTransports>true</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- swarm/clock: every control tick; reliable, a short history so a tick is never overwritten unseen. -->
    <data_writer profile_name="swarm/clock">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos><resourceLimitsQos><max_samples>16384</max_samples><max_instances>256</max_instances><max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/clock">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos><resourceLimitsQos><max_samples>16384</max_samples><max_instances>256</max_instances><max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/clock in realtime, as an agent reads it besides the reliable reader once the world says it runs
         in realtime: best effort, so that a lost tick never holds back the ones after it while it is repaired
         (the writer keeps 64 ticks, so a repair is waited for, and at 30 % loss that took over 0.5 s: the
         world's failsafe timeout). The agent answers the newest tick either reader has. -->
    <data_reader profile_name="swarm/clock/realtime">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos><resourceLimitsQos><max_samples>16384</max_samples><max_instances>256</max_instances><max_samples_per_instance>64</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/ground_truth: latest value per vehicle. -->
    <data_writer profile_name="swarm/ground_truth">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/ground_truth">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/world: the scenario's world for watchers, written once; a late reader gets it at once. Up to 1.1 MB
         (16384 obstacles), so buffers are sized to the sample written, not to the type's largest size. -->
    <data_writer profile_name="swarm/world">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/world">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/fleet: every vehicle's ground truth at 20 Hz of sim time, for watchers (the view, the launcher);
         best effort and volatile: the world never waits for or repairs a sample to a watcher. -->
    <data_writer profile_name="swarm/fleet">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>4</max_samples><max_instances>1</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/fleet">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>4</max_samples><max_instances>1</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/lidar: ~100 kB per scan (fragmented over UDP, whole over SHM); readers filter to their own key.
         The last 4 per key: over a lossy link nearly every scan loses one of its ~80 packets, and its repair
         (a heartbeat, then a round trip) outlasts the 0.1 s to the next scan. With 1 kept, the writer had
         dropped each scan before it could repair it: at 10 % loss and 50 ms each way an agent got 4 scans in
         120 s and flew the forest blind. -->
    <data_writer profile_name="swarm/lidar">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/lidar">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/control: one command per tick and vehicle; reliable in lockstep. -->
    <data_writer profile_name="swarm/control">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos><resourceLimitsQos><max_samples>4096</max_samples><max_instances>256</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/control">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos><resourceLimitsQos><max_samples>4096</max_samples><max_instances>256</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/control in realtime, as the world reads it: best effort, so that a lost command never holds back
         the ones after it until it is repaired (the next one supersedes it). -->
    <data_reader profile_name="swarm/control/realtime">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos><resourceLimitsQos><max_samples>4096</max_samples><max_instances>256</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/pose: the agent's own estimate for its peers; latest value per agent. -->
    <data_writer profile_name="swarm/pose">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>1024</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/pose">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>1024</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/path, swarm/trajectory, swarm/status: the last samples per agent survive for late joiners. -->
    <data_writer profile_name="swarm/path">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>1024</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/path">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>1024</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="swarm/trajectory">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>1024</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/trajectory">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos><resourceLimitsQos><max_samples>1024</max_samples><max_instances>256</max_instances><max_samples_per_instance>4</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="swarm/status">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/status">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos><resourceLimitsQos><max_samples>256</max_samples><max_instances>256</max_instances><max_samples_per_instance>1</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/priority: requests must not overwrite each other unseen, so a deeper history per agent. -->
    <data_writer profile_name="swarm/priority">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos><resourceLimitsQos><max_samples>4096</max_samples><max_instances>256</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/priority">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos><resourceLimitsQos><max_samples>4096</max_samples><max_instances>256</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec></lease_duration>
          <announcement_period><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm/collision: every event counts; keep them all for readers that join during the mission. -->
    <data_writer profile_name="swarm/collision">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos><resourceLimitsQos><max_samples>256000</max_samples><max_instances>256</max_instances><max_samples_per_instance>1000</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="swarm/collision">
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos><resourceLimitsQos><max_samples>256000</max_samples><max_instances>256</max_instances><max_samples_per_instance>1000</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- swarm-spy's readers. "spy": best effort and volatile, so that a writer never waits for (or repairs
         samples to) a spy; for the streams (clock, ground truth, lidar, control, pose). "spy-latched": for the
         topics whose last samples survive for late joiners (path, priority, trajectory, status, collision),
         reliable and transient local, so that the spy sees them at once; their writers keep a bounded
         history and never block on a reader either. -->
    <data_reader profile_name="spy">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos><resourceLimitsQos><max_samples>65536</max_samples><max_instances>256</max_instances><max_samples_per_instance>256</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>
    <!-- "spy-every": the recorder's streams, reliable and volatile, so that a sample lost on a loaded host is
         repaired; their writers keep a bounded history (KEEP_LAST) and never wait for it. (A topic whose writers
         are best effort, swarm/fleet, is read with "spy": a reliable reader would match none.) -->
    <data_reader profile_name="spy-every">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos><resourceLimitsQos><max_samples>65536</max_samples><max_instances>256</max_instances><max_samples_per_instance>256</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>
    <data_reader profile_name="spy-latched">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos><resourceLimitsQos><max_samples>4096</max_samples><max_instances>256</max_instances><max_samples_per_instance>16</max_samples_per_instance></resourceLimitsQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

  </profiles>
</dds>
