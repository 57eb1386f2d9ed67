"""The mechanical model of Meder, Naselli and Mazzolai 2022 (petioles as large-deflection
beams, rigid laminae, wind, contact) and its ROS 2 nodes."""
