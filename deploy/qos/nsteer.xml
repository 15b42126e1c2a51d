<?xml version="1.0" encoding="UTF-8" ?>
<!--
  nsteer QoS profiles (Fast DDS 2.9 XML). Code names a QoS class (runtime::Qos); the DdsExecutor
  creates every writer with the data_writer profile and every reader with the data_reader
  profile of that class name. The participant profile is chosen per launch file (qos_profile).
  Every profile is documented in README.md beside this file; keep the two in step.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- UDP for udp_only: samples above maxMessageSize are fragmented by RTPS. Larger socket
           buffers so a burst of fragments of a 1 MB image is not dropped by the kernel. -->
      <transport_descriptor>
        <transport_id>nsteer_udpv4</transport_id>
        <type>UDPv4</type>
        <maxMessageSize>65500</maxMessageSize>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- Same host over shared memory, other hosts over UDP (Fast DDS builtin transports).
         Discovery: a participant that stops announcing is dropped after 3 s (Fast DDS default 20 s). -->
    <participant profile_name="default">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>3</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- UDPv4 only, no shared memory: what two hosts see, reproduced on one. -->
    <participant profile_name="udp_only">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>3</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>nsteer_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Discovery-server client, UDPv4 only, no multicast: every node of a deployment whose
         network has no multicast. Discovery goes through `fastdds discovery -i 0` (deploy/README.md);
         a client learns only the endpoints that match its own. -->
    <participant profile_name="discovery_client">
      <rtps>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <!-- The prefix of `fastdds discovery -i 0`. The locator is the default, a server on
                   this host; the launch file's discovery_server (or $NSTEER_DISCOVERY_SERVER)
                   replaces it. -->
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <leaseDuration>
              <sec>3</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>nsteer_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Discovery-server SUPER_CLIENT: learns every endpoint of the domain, for tools that must
         see every topic (recorder, nsteer topic, the console). -->
    <participant profile_name="discovery_super_client">
      <rtps>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SUPER_CLIENT</discoveryProtocol>
            <discoveryServersList>
              <!-- The prefix of `fastdds discovery -i 0`. The locator is the default, a server on
                   this host; the launch file's discovery_server (or $NSTEER_DISCOVERY_SERVER)
                   replaces it. -->
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <leaseDuration>
              <sec>3</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>nsteer_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- sensor: high-rate measurements; the newest one matters, a lost one is replaced by the next. -->
    <data_writer profile_name="sensor">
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
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="sensor">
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
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- state: the latest state of a device or estimator, delivered reliably. -->
    <data_writer profile_name="state">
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
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="state">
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
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- command: reliable, newest only, with a deadline so a silent commander is noticed.
         The writer offers 100 ms, the reader requests 200 ms: offered must be <= requested
         or the two never match. -->
    <data_writer profile_name="command">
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
          <kind>VOLATILE</kind>
        </durability>
        <deadline>
          <period>
            <sec>0</sec>
            <nanosec>100000000</nanosec>
          </period>
        </deadline>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="command">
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
          <kind>VOLATILE</kind>
        </durability>
        <deadline>
          <period>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </period>
        </deadline>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- image: large samples (64 KB to several MB), reliable, two in flight. Memory grows with
         the largest sample seen (unbounded sequence), it is not preallocated at the IDL bound. -->
    <data_writer profile_name="image">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>2</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="image">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>2</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- event: warnings and faults; a late joiner (console, recorder) still gets the last 100. -->
    <data_writer profile_name="event">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>100</depth>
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
    </data_writer>
    <data_reader profile_name="event">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>100</depth>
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

    <!-- heartbeat: 2 Hz per node, best effort; automatic liveliness, so a reader learns that a
         writer's participant died within the lease (writer offers 1 s <= reader requests 2 s).
         The reader keeps 32 because every node of a participant shares one keyless topic. -->
    <data_writer profile_name="heartbeat">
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
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>1</sec>
          </lease_duration>
          <announcement_period>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </announcement_period>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="heartbeat">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration>
            <sec>2</sec>
          </lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- operator_command: system/command (START, STOP, RETRACT, RESET, recorder control). Reliable
         and a history of 32 at both ends, so a STOP followed at once by a RESET is delivered as two
         commands (with keep last 1 the STOP could be overwritten before it was taken). No deadline:
         operator commands are rare by nature. -->
    <data_writer profile_name="operator_command">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="operator_command">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
