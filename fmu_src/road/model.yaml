# Road: height profile under each of the six wheels (docs/tires.md, docs/road.md).
# Profiles for the left (fl ml rl) and right (fr mr rr) tracks are built once at set-up on a uniform
# grid over [x_start, x_start + length]; a step is one linear interpolation per wheel.  Outside the
# grid the road is flat (height 0, slope 0).  Each track is flat across its width; the tilt turns
# the ground as a plane.  With envelope_radius > 0 the cam outputs give the profile as a disc of
# that radius sees it, at five points spread over a row around each hub (the cams of an enveloping
# tire, which says how long the row is).  The road has no state.
name: road
description: Road height under each wheel (ISO 8608 random, obstacle test track, or CSV profile)
model_exchange: false
sources: [road.c, envelope.c, model.c]
variables:
  # ---- profile source ----------------------------------------------------------------------------
  - name: mode
    type: String
    causality: parameter
    start: iso8608
    allowed: [iso8608, track, csv]
    description: "iso8608 = ISO 8608 random profile; track = obstacle list (track_file); csv = measured profile (profile_file)"
  # ---- grid --------------------------------------------------------------------------------------
  - name: x_start
    causality: parameter
    unit: m
    start: -10.0
    description: Global x of the first grid point
  - name: length
    causality: parameter
    unit: m
    start: 200.0
    description: Grid length (> 0, rounded to a whole number of dx); the ISO 8608 period
  - name: dx
    causality: parameter
    unit: m
    start: 0.01
    description: Grid spacing (> 0)
  - name: envelope_radius
    causality: parameter
    unit: m
    start: 0.0
    min: 0.0
    description: "Radius of the disc the cam outputs envelope the profile with (an enveloping tire's cam: its unloaded radius); 0 = the profile itself"
  - name: fade_in_start
    causality: parameter
    unit: m
    start: 0.0
    description: Global x where the profile starts to fade in (heights are 0 before it when fade_in_length > 0)
  - name: fade_in_length
    causality: parameter
    unit: m
    start: 0.0
    min: 0.0
    description: Length of the half-cosine fade-in of the profile (0 = no fade), so a machine rolls onto it from flat ground
  - name: tilt_height
    causality: parameter
    unit: m
    start: 0.0
    description: "Lateral tilt in time: the ground turns as a plane about the left track's line until the right track is this much higher, over tilt_time (half-cosine), so a standing machine is put on a lateral slope quasi-statically (slope = atan(tilt_height / track_width))"
  - name: tilt_time
    causality: parameter
    unit: s
    start: 1.0
    min: 1.0e-3
    description: Time over which the right track rises by tilt_height
  # ---- ISO 8608 ----------------------------------------------------------------------------------
  - name: iso_class
    type: String
    causality: parameter
    start: F
    allowed: [A, B, C, D, E, F, G, H]
    description: "ISO 8608 class; geometric-mean G_d(0.1 cycles/m) = 4^(k+1) 1e-6 m^3, k = 1 (A) .. 8 (H) (ISO 8608; docs/data-sources.md)"
  - name: waviness
    causality: parameter
    unit: "1"
    start: 2.0
    description: PSD exponent w, G_d(n) = G_d(n0) (n/n0)^-w (> 0)
  - name: seed
    type: Integer
    causality: parameter
    start: 1
    description: Seed of the splitmix64 generator of the random phases
  - name: n_min
    causality: parameter
    unit: 1/m
    start: 0.011
    description: Lowest spatial frequency of the ISO band (cycles/m)
  - name: n_max
    causality: parameter
    unit: 1/m
    start: 2.83
    description: Highest spatial frequency of the ISO band (cycles/m), below 1/(2 dx)
  - name: track_width
    causality: parameter
    unit: m
    start: "vehicle:layout.track"
    description: "Lateral distance between the left and right tracks (the machine's track): sets the left/right coherence of ISO 8608 profiles and the tilt's plane"
  # ---- files -------------------------------------------------------------------------------------
  - name: track_file
    type: String
    causality: parameter
    start: ""
    description: "mode track: CSV position,side,height,length,shape; empty = resources/skogforsk_track_estimate.csv; relative paths from the working directory"
  - name: profile_file
    type: String
    causality: parameter
    start: ""
    description: "mode csv: CSV x,z_left,z_right (or x,z for both tracks), x strictly increasing; relative paths from the working directory"
  # ---- inputs ------------------------------------------------------------------------------------
  - name: hub_x
    per_wheel: true
    causality: input
    unit: m
    start: 0.0
    description: Global x of the wheel hub
  - name: hub_y
    per_wheel: true
    causality: input
    unit: m
    start: 0.0
    description: "Global y of the wheel hub (where the tilted plane is evaluated; the tracks run at y = +-track_width/2)"
  - name: cam_half_base
    per_wheel: true
    causality: input
    unit: m
    start: 0.0
    description: "Half the length of an enveloping tire's row of cams (from the tire; 0 = every cam under the hub)"
  # ---- outputs -----------------------------------------------------------------------------------
  - name: road_z
    per_wheel: true
    causality: output
    unit: m
    depends: [hub_x, hub_y]
    description: Road height under the hub (0 off the grid, plus the tilted plane)
  - name: road_dzdx
    per_wheel: true
    causality: output
    unit: "1"
    depends: [hub_x]
    description: Road slope dz/dx under the hub (slope of the linear interpolant; times forward speed = road vertical rate)
  - name: road_dzdy
    per_wheel: true
    causality: output
    unit: "1"
    description: "Cross slope dz/dy of the ground under the hub (the tilt's plane; 0 on an untilted road)"
  - name: road_vz
    per_wheel: true
    causality: output
    unit: m/s
    depends: [hub_y]
    description: Rate of change in time of the road height under a fixed point (the lateral tilt's rate; 0 otherwise)
  - name: cam_radius
    causality: output
    unit: m
    description: "envelope_radius, for a tire to check that the road envelopes with its cam"
  - name: cam_base
    per_wheel: true
    causality: output
    on_demand: true
    unit: m
    depends: [cam_half_base]
    description: "Length of the row of cams these cam outputs were computed for (2 cam_half_base)"
  - name: cam_z_0
    per_wheel: true
    causality: output
    on_demand: true
    unit: m
    depends: [hub_x, hub_y, cam_half_base]
    description: "Cam 0 of 5, centred above hub_x + (0/4 - 1) cam_half_base: the mean, over a strip cam_half_base / 2 wide, of the lowest point of a disc of envelope_radius resting on the track (with envelope_radius 0, or cam_half_base 0: the point value)"
  - name: cam_dzdx_0
    per_wheel: true
    causality: output
    on_demand: true
    unit: "1"
    depends: [hub_x, cam_half_base]
    description: "Derivative of cam_z_0 along x (the envelope's change across the strip over its width)"
  - name: cam_z_1
    per_wheel: true
    causality: output
    on_demand: true
    unit: m
    depends: [hub_x, hub_y, cam_half_base]
    description: "Cam 1 of 5, centred above hub_x + (2/4 - 1) cam_half_base: the mean, over a strip cam_half_base / 2 wide, of the lowest point of a disc of envelope_radius resting on the track (with envelope_radius 0, or cam_half_base 0: the point value)"
  - name: cam_dzdx_1
    per_wheel: true
    causality: output
    on_demand: true
    unit: "1"
    depends: [hub_x, cam_half_base]
    description: "Derivative of cam_z_1 along x (the envelope's change across the strip over its width)"
  - name: cam_z_2
    per_wheel: true
    causality: output
    on_demand: true
    unit: m
    depends: [hub_x, hub_y, cam_half_base]
    description: "Cam 2 of 5, centred above hub_x + (4/4 - 1) cam_half_base: the mean, over a strip cam_half_base / 2 wide, of the lowest point of a disc of envelope_radius resting on the track (with envelope_radius 0, or cam_half_base 0: the point value)"
  - name: cam_dzdx_2
    per_wheel: true
    causality: output
    on_demand: true
    unit: "1"
    depends: [hub_x, cam_half_base]
    description: "Derivative of cam_z_2 along x (the envelope's change across the strip over its width)"
  - name: cam_z_3
    per_wheel: true
    causality: output
    on_demand: true
    unit: m
    depends: [hub_x, hub_y, cam_half_base]
    description: "Cam 3 of 5, centred above hub_x + (6/4 - 1) cam_half_base: the mean, over a strip cam_half_base / 2 wide, of the lowest point of a disc of envelope_radius resting on the track (with envelope_radius 0, or cam_half_base 0: the point value)"
  - name: cam_dzdx_3
    per_wheel: true
    causality: output
    on_demand: true
    unit: "1"
    depends: [hub_x, cam_half_base]
    description: "Derivative of cam_z_3 along x (the envelope's change across the strip over its width)"
  - name: cam_z_4
    per_wheel: true
    causality: output
    on_demand: true
    unit: m
    depends: [hub_x, hub_y, cam_half_base]
    description: "Cam 4 of 5, centred above hub_x + (8/4 - 1) cam_half_base: the mean, over a strip cam_half_base / 2 wide, of the lowest point of a disc of envelope_radius resting on the track (with envelope_radius 0, or cam_half_base 0: the point value)"
  - name: cam_dzdx_4
    per_wheel: true
    causality: output
    on_demand: true
    unit: "1"
    depends: [hub_x, cam_half_base]
    description: "Derivative of cam_z_4 along x (the envelope's change across the strip over its width)"
