<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile of camera_node and tracker_node (leaf_tracking/dds_profile.py points
     FASTRTPS_DEFAULT_PROFILES_FILE here unless a profile is set already): the built-in
     transports (shared memory + UDPv4) with a 16 MB shared-memory segment instead of 512 kB.
     With 512 kB a writer holds one 640x480 frame in flight: at 900 fps a reader that is a frame
     late loses it (measured: ~10 % of the frames lost to a bare subscriber). 16 MB hold ~50
     such frames (6 of 1280x1024 16-bit). Installed to share/leaf_tracking/config; documented in
     docs/tracking.md ("Live at 900 fps"). Set FASTRTPS_DEFAULT_PROFILES_FILE to a profile of
     your own to replace it.
     This variant is taken when ROS_AUTOMATIC_DISCOVERY_RANGE is SUBNET or SYSTEM_DEFAULT: UDP
     on every interface, as Fast DDS's built-in transports. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>leafwind_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>leafwind_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="leafwind_large_frames" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>leafwind_shm</transport_id>
        <transport_id>leafwind_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
