# Base station of the fig-3.1 network: S1 and S4 known, S2, S3, S5 estimated collaboratively.
swarm: lab
transport: {kind: mqtt, host: 127.0.0.1, port: 1883}
estimator:
  plugin: gaussian          # or joint, tracker, or a path to your own plugin .so
  params: {refine_within_wave: true}
rate_hz: 1                  # estimator runs per second
window_s: 60                # measurements older than this leave the window
max_measurements: 20000
max_future_s: 1             # drop measurements stamped further ahead of the base's time
max_new_landmarks: 16       # target ids not in units/landmarks located at a time, at most
schedule: {slot_s: 0.5, horizon_slots: 8, enabled: true}
units:
  - {id: S1, known: true, pose: [0, 0, 0.6], targets: [S2, S3]}
  - {id: S2, targets: [S1, S3, S4]}
  - {id: S3, targets: [S1, S2, S4, S5]}
  - {id: S4, known: true, pose: [5000, 2500, -2.6], targets: [S2, S3, S5]}
  - {id: S5, targets: [S3, S4]}
