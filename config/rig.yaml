# One HITL rig: where its processes meet over DDS and how the simulator's
# real-time loop runs. Read by xvert::rig::LoadRig (idl/rig/include/xvert/rig/rig_config.hpp); strict.
name: loopback

dds:
  domain_id: 0                 # DDS domain [0, 232]
  partition: xvert_rig0        # one partition per rig: rigs on one network stay apart
  qos_file: dds/xvert_qos.xml  # Fast DDS XML profiles, relative to this file
  shared_memory: true          # false: UDPv4 only (what crosses a real network)
  initial_peers: []            # unicast discovery peers, e.g. ["10.0.0.2"]; [] = multicast

security:                      # DDS Security (hil_server/README.md, "DDS Security"); --no-security turns it off
  enabled: true                # authenticate every role, access control, commands encrypted
  directory: ../build/security # CA, identities, signed governance/permissions (scripts/security_setup.sh); relative to this file; XVERT_SECURITY_DIR overrides

loop:
  rate_hz: 200                 # must equal 1 / dt_s of the gain preset
  priority: 80                 # SCHED_FIFO priority of the loop thread
  cpu: 1                       # CPU the loop thread is pinned to (-1: not pinned)
  lock_memory: true            # mlockall(MCL_CURRENT | MCL_FUTURE)
  lockstep_timeout_ms: 100     # lockstep: how long to wait for a frame's command
  command_apply: arrival       # a command takes effect at its arrival (arrival) or at the next frame (next_frame)
  stale_after_periods: 2       # the command path is stale after this many periods without a new command
  failsafe: hold               # then: hold (keep the last command, report), hover, motors_off or stop
  dds_cpu: 0                   # CPU of the DDS threads (-1: not pinned)
  dds_priority: 0              # their SCHED_FIFO priority, below the loop's (0: SCHED_OTHER)

fc_link:                       # hil_server <-> flight controller (drivers/PROTOCOL.md); its flags override
  transport: udp               # udp | can
  fc_address: 127.0.0.1:47801  # UDP: the FC's address:port (the only accepted source)
  bind: 127.0.0.1:47800        # UDP: the server's local address:port
  can_interface: can0          # CAN: the SocketCAN interface (e.g. can0, vcan0)
  can_fd: false                # CAN: CAN FD frames (2 per message) instead of classic 8-byte frames
  can_base_id: 0x120           # CAN: the downlink's identifier; the uplink's is base + 1 (even, <= 0x7FE)
