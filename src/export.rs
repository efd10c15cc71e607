//! Exports of a planned path or a flown track for vehicles and GIS tools (MODEL.md §15's
//! projection about `domain.origin_lonlat`): GeoJSON (RFC 7946), GPX 1.1, a ROS
//! `nav_msgs/Path` in YAML, a MOOS-IvP waypoint behaviour, and CSV waypoints.
