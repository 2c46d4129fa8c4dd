# One HITL rig: where its processes meet over DDS and how the simulator's
# real-time loop runs. Read by xvert::sim::LoadRig (config_io.hpp); strict.
name: loopback

dds:
  domain_id: 0                 # DDS domain [0, 232]
  partition: xvert_rig0        # one partition per rig: rigs on one network stay apart
  qos_file: dds/xvert_qos.xml  # Fast DDS XML profiles, relative to this file
  shared_memory: true          # false: UDPv4 only (what crosses a real network)
  initial_peers: []            # unicast discovery peers, e.g. ["10.0.0.2"]; [] = multicast

loop:
  rate_hz: 200                 # must equal 1 / dt_s of the gain preset
  priority: 80                 # SCHED_FIFO priority of the loop thread
  cpu: 1                       # CPU the loop thread is pinned to (-1: not pinned)
  lock_memory: true            # mlockall(MCL_CURRENT | MCL_FUTURE)
  lockstep_timeout_ms: 100     # lockstep: how long to wait for a frame's command
  dds_cpu: 0                   # CPU of the DDS threads (-1: not pinned)
