<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.x XML profiles of the xvert-hitl rig (config/rig.yaml: dds.qos_file).
  Read by xvert::dds::Participant (idl/src/participant.cpp), whose built-in QoS
  (used when no file is given) equal these; tests/dds/participant_test.cc checks
  that they do.

    xvert_participant        participant: discovery timing
    periodic  (writer/reader) 200 Hz streams: SensorFrame, ActuatorCommand,
                              VehicleState, FcTelemetry
    stats     (writer/reader) 1 Hz statistics: LoopStats, LinkStats

  Set in code from DdsConfig, not here: the participant name, the transports
  (shared memory + UDPv4, or UDPv4 only), the initial peers, the partition
  (on the Publisher and Subscriber), and data sharing (off when UDPv4 only).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>

    <participant profile_name="xvert_participant">
      <rtps>
        <name>xvert</name>
        <builtin>
          <discovery_config>
            <!-- A vanished process is dropped after 10 s; announced every 2 s. -->
            <leaseDuration>
              <sec>10</sec>
              <nanosec>0</nanosec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>2</sec>
              <nanosec>0</nanosec>
            </leaseAnnouncement>
            <!-- Five announcements 100 ms apart at start-up. -->
            <initialAnnouncements>
              <count>5</count>
              <period>
                <sec>0</sec>
                <nanosec>100000000</nanosec>
              </period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- periodic: the newest sample is the only one worth having. Best effort,
         so Write() never waits for a reader; max_blocking_time (1 ms) bounds
         its wait for the writer's own history lock. Preallocated history: the
         types are fixed-size, so no allocation per sample.
         extra_samples: with data sharing (same host, shared memory allowed) a
         reader takes samples straight from the writer's payload pool, which
         is history depth + extra_samples long; the default (1 extra) loses
         every sample a reader is more than ~5 ms late for, whatever its own
         depth. 100 extra is 0.5 s at 200 Hz, a few kB of shared memory. -->
    <data_writer profile_name="periodic">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <extra_samples>100</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
          <max_blocking_time>
            <sec>0</sec>
            <nanosec>1000000</nanosec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <publishMode>
          <kind>SYNCHRONOUS</kind>
        </publishMode>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>

    <data_reader profile_name="periodic">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_reader>

    <!-- stats: a monitor that joins late still gets the last sample
         (transient local). KEEP_LAST never waits for acknowledgements;
         max_blocking_time (10 ms) bounds the lock wait of a write. -->
    <data_writer profile_name="stats">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time>
            <sec>0</sec>
            <nanosec>10000000</nanosec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <publishMode>
          <kind>SYNCHRONOUS</kind>
        </publishMode>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <data_reader profile_name="stats">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

  </profiles>
</dds>
