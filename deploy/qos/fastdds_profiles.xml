<?xml version="1.0" encoding="UTF-8" ?>
<!--
  QoS profiles of every UVMS node (DESIGN.md section 2). Loaded by the dds/ layer from the
  scenario's dds.profiles_file; nothing in the code sets QoS.

  The network is not here: each participant's transport (UDPv4 on dds.interfaces, loopback by
  default), its discovery peers (dds.peers, probing as many participant indices as the graph
  has participants) or its discovery server (dds.discovery: server) are generated from the
  scenario (dds/network.cpp, DESIGN.md section 10.6). Shared memory is off: it leaves files in
  /dev/shm after a crash, and other DDS implementations on the host speak only UDP anyway.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="uvms_participant">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>10</sec></leaseDuration>
          <!-- A participant that joins learns of the others only from their periodic
               announcements: 100 ms bounds how long a node started last stays unknown to
               uvms-compose, the recorder and the tests (1 s lost whole short runs). -->
          <leaseAnnouncement><sec>0</sec><nanosec>100000000</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>

  <!-- The 1 kHz streams (state, command, estimate, reference, truth). The writer keeps one
       second of history for a slow reader such as the recorder, and offers it to readers that
       match late (TRANSIENT_LOCAL): a writer that has matched a reader may send before that
       reader has matched the writer, and the reader then drops those samples. Across vendors
       this lost the first samples (a Cyclone recorder missed 700 of 2000 Fast DDS commands,
       a Cyclone reader the first of 5000 samples). The recorder's readers (stream_reader_history)
       request the history; every other reader stays VOLATILE and gets none (a restarted
       optimiser given 1000 old samples did not recover in the fault test). -->
  <data_writer profile_name="stream_writer">
    <topic>
      <historyQos>
        <kind>KEEP_LAST</kind>
        <depth>1000</depth>
      </historyQos>
      <resourceLimitsQos>
        <max_samples>32000</max_samples>
        <max_instances>32</max_instances>
        <max_samples_per_instance>1000</max_samples_per_instance>
        <allocated_samples>1000</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability>
        <kind>RELIABLE</kind>
        <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
      </reliability>
      <durability>
        <kind>TRANSIENT_LOCAL</kind>
      </durability>
    </qos>
    <!-- A short heartbeat lets readers acknowledge quickly: the lockstep plant waits for
         acknowledgements every 500 steps (bench/README.md, lockstep real-time factor). -->
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod>
    </times>
    <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
  </data_writer>

  <!-- Control-loop readers: a short history; the node takes the newest sample. -->
  <data_reader profile_name="stream_reader">
    <topic>
      <historyQos>
        <kind>KEEP_LAST</kind>
        <depth>16</depth>
      </historyQos>
      <resourceLimitsQos>
        <max_samples>512</max_samples>
        <max_instances>32</max_instances>
        <max_samples_per_instance>16</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
    </times>
    <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
  </data_reader>

  <!-- Readers that must see every sample the loop needs (observer, controller and optimiser in
       lockstep, tests): KEEP_ALL, so a full history withholds acknowledgement instead of
       dropping. -->
  <data_reader profile_name="stream_reader_all">
    <topic>
      <historyQos>
        <kind>KEEP_ALL</kind>
      </historyQos>
      <resourceLimitsQos>
        <max_samples>160000</max_samples>
        <max_instances>32</max_instances>
        <max_samples_per_instance>5000</max_samples_per_instance>
        <allocated_samples>1000</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>VOLATILE</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
    </times>
    <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
  </data_reader>

  <!-- uvms/gains: the latest gains of every optimiser instance survive for a late joiner. -->
  <!-- The recorder's and the tests' readers of a whole stream: the same, and TRANSIENT_LOCAL,
       so that what the writer sent before this reader had matched it still arrives. -->
  <data_reader profile_name="stream_reader_history">
    <topic>
      <historyQos>
        <kind>KEEP_ALL</kind>
      </historyQos>
      <resourceLimitsQos>
        <max_samples>160000</max_samples>
        <max_instances>32</max_instances>
        <max_samples_per_instance>5000</max_samples_per_instance>
        <allocated_samples>1000</allocated_samples>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
    </times>
    <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
  </data_reader>

  <!-- uvms/gains: the latest gains of every optimiser instance survive for a late joiner. -->
  <data_writer profile_name="latched_writer">
    <topic>
      <historyQos>
        <kind>KEEP_LAST</kind>
        <depth>1</depth>
      </historyQos>
      <resourceLimitsQos>
        <max_samples>256</max_samples>
        <max_instances>256</max_instances>
        <max_samples_per_instance>1</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>

  <data_reader profile_name="latched_reader">
    <topic>
      <historyQos>
        <kind>KEEP_LAST</kind>
        <depth>1</depth>
      </historyQos>
      <resourceLimitsQos>
        <max_samples>256</max_samples>
        <max_instances>256</max_instances>
        <max_samples_per_instance>1</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
  </data_reader>

  <!-- A latched reader that keeps every sample (recorder, tests). -->
  <data_reader profile_name="latched_reader_all">
    <topic>
      <historyQos>
        <kind>KEEP_ALL</kind>
      </historyQos>
      <resourceLimitsQos>
        <max_samples>64000</max_samples>
        <max_instances>64</max_instances>
        <max_samples_per_instance>1000</max_samples_per_instance>
      </resourceLimitsQos>
    </topic>
    <qos>
      <reliability><kind>RELIABLE</kind></reliability>
      <durability><kind>TRANSIENT_LOCAL</kind></durability>
    </qos>
  </data_reader>
</profiles>
