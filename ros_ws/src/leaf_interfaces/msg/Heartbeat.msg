# Liveness of a Leafwind node (the plumbing check every package's first node publishes).

std_msgs/Header header
string node_name
string package
uint64 count               # heartbeats sent since start
float64 uptime_s           # [s]
