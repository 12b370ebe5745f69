# The Phase II fleet (thesis §5.2). Instance i (0-based, in list order) is PX4 instance i:
# sysid i+1, stub ports 18570+i (GCS link) and 14580+i (API link), companion udpin on
# api_port (default 14540+i; 24540+i above instance 9, see docs/architecture.md).
gcs: {host: 127.0.0.1, port: 14550}
vehicles:
  - {id: uav_1, type: physical, start: charging_station_1}
  - {id: uav_2, type: inspection, start: charging_station_2}
  - {id: uav_3, type: safety, start: charging_station_3}
  - {id: uav_4, type: safety, start: charging_station_4}
  - {id: uav_5, type: safety, start: charging_station_5}
