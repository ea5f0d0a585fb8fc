<?xml version="1.0" encoding="UTF-8"?>
<!-- The HMC controller of fmi3/hmc_pid.c (FMI 3.0; value references in ../hmc_law.h, the FMI 2.0 FMU's). Start values: the built-in defaults. -->
<fmiModelDescription fmiVersion="3.0" modelName="hmc_pid" instantiationToken="{5b1f0f3e-8c59-4b7a-9a39-2d6c1e0f4a71}"
  description="The study's HMC PID loops (hmc-cosim controller-node/control/src/hmc.rs) as a co-simulation FMU"
  generationTool="hand-written C (hmc-cosim examples/fmu/hmc_pid)" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="hmc_pid" canHandleVariableCommunicationStepSize="true" canBeInstantiatedOnlyOncePerProcess="false"
    canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false"
    hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false"/>
  <UnitDefinitions>
    <Unit name="m"/>
    <Unit name="s"/>
    <Unit name="rad"/>
    <Unit name="rad/s"/>
    <Unit name="m/s"/>
    <Unit name="rad/s2"/>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="60.0" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="70" causality="independent" variability="continuous" description="simulation time" unit="s"/>
    <Float64 name="xy_table.kp" valueReference="0" causality="parameter" variability="fixed" initial="exact" description="XY table x^h: e_x^h [m] -> stroke reference [m]: proportional gain K_p" start="3.0"/>
    <Float64 name="xy_table.ti" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="XY table x^h: e_x^h [m] -> stroke reference [m]: integral time T_i (0: no integral)" start="1.0" unit="s"/>
    <Float64 name="xy_table.td" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="XY table x^h: e_x^h [m] -> stroke reference [m]: derivative time T_d (0: no derivative)" start="0.1" unit="s"/>
    <Float64 name="xy_table.derivative_filter" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="XY table x^h: e_x^h [m] -> stroke reference [m]: derivative filter ratio N" start="10.0"/>
    <Float64 name="xy_table.output_limit" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="XY table x^h: e_x^h [m] -> stroke reference [m]: output limit" start="0.5" unit="m"/>
    <Float64 name="xy_table.rate_limit" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="XY table x^h: e_x^h [m] -> stroke reference [m]: output rate limit" start="0.5" unit="m/s"/>
    <Float64 name="xy_table.tracking_time" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="XY table x^h: e_x^h [m] -> stroke reference [m]: anti-windup tracking time T_t (0: sqrt(T_i T_d), or T_i)" start="0.0" unit="s"/>
    <Float64 name="xy_table_y.kp" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="XY table y^h: e_y^h [m] -> stroke reference [m]: proportional gain K_p" start="1.0"/>
    <Float64 name="xy_table_y.ti" valueReference="8" causality="parameter" variability="fixed" initial="exact" description="XY table y^h: e_y^h [m] -> stroke reference [m]: integral time T_i (0: no integral)" start="0.05" unit="s"/>
    <Float64 name="xy_table_y.td" valueReference="9" causality="parameter" variability="fixed" initial="exact" description="XY table y^h: e_y^h [m] -> stroke reference [m]: derivative time T_d (0: no derivative)" start="0.15" unit="s"/>
    <Float64 name="xy_table_y.derivative_filter" valueReference="10" causality="parameter" variability="fixed" initial="exact" description="XY table y^h: e_y^h [m] -> stroke reference [m]: derivative filter ratio N" start="10.0"/>
    <Float64 name="xy_table_y.output_limit" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="XY table y^h: e_y^h [m] -> stroke reference [m]: output limit" start="0.5" unit="m"/>
    <Float64 name="xy_table_y.rate_limit" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="XY table y^h: e_y^h [m] -> stroke reference [m]: output rate limit" start="0.5" unit="m/s"/>
    <Float64 name="xy_table_y.tracking_time" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="XY table y^h: e_y^h [m] -> stroke reference [m]: anti-windup tracking time T_t (0: sqrt(T_i T_d), or T_i)" start="0.0" unit="s"/>
    <Float64 name="gyroscope.kp" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="gyroscopes: roll error [rad] -> precession rate reference [rad/s]: proportional gain K_p" start="9.5"/>
    <Float64 name="gyroscope.ti" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="gyroscopes: roll error [rad] -> precession rate reference [rad/s]: integral time T_i (0: no integral)" start="0.465" unit="s"/>
    <Float64 name="gyroscope.td" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="gyroscopes: roll error [rad] -> precession rate reference [rad/s]: derivative time T_d (0: no derivative)" start="0.8" unit="s"/>
    <Float64 name="gyroscope.derivative_filter" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="gyroscopes: roll error [rad] -> precession rate reference [rad/s]: derivative filter ratio N" start="10.0"/>
    <Float64 name="gyroscope.output_limit" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="gyroscopes: roll error [rad] -> precession rate reference [rad/s]: output limit" start="1.0" unit="rad/s"/>
    <Float64 name="gyroscope.rate_limit" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="gyroscopes: roll error [rad] -> precession rate reference [rad/s]: output rate limit" start="2.0" unit="rad/s2"/>
    <Float64 name="gyroscope.tracking_time" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="gyroscopes: roll error [rad] -> precession rate reference [rad/s]: anti-windup tracking time T_t (0: sqrt(T_i T_d), or T_i)" start="0.0" unit="s"/>
    <Float64 name="cog_shift.kp" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="COG shift: -gyro angle [rad] -> counterweight position reference [m]: proportional gain K_p" start="1.0"/>
    <Float64 name="cog_shift.ti" valueReference="22" causality="parameter" variability="fixed" initial="exact" description="COG shift: -gyro angle [rad] -> counterweight position reference [m]: integral time T_i (0: no integral)" start="15.0" unit="s"/>
    <Float64 name="cog_shift.td" valueReference="23" causality="parameter" variability="fixed" initial="exact" description="COG shift: -gyro angle [rad] -> counterweight position reference [m]: derivative time T_d (0: no derivative)" start="0.0" unit="s"/>
    <Float64 name="cog_shift.derivative_filter" valueReference="24" causality="parameter" variability="fixed" initial="exact" description="COG shift: -gyro angle [rad] -> counterweight position reference [m]: derivative filter ratio N" start="10.0"/>
    <Float64 name="cog_shift.output_limit" valueReference="25" causality="parameter" variability="fixed" initial="exact" description="COG shift: -gyro angle [rad] -> counterweight position reference [m]: output limit" start="4.0" unit="m"/>
    <Float64 name="cog_shift.rate_limit" valueReference="26" causality="parameter" variability="fixed" initial="exact" description="COG shift: -gyro angle [rad] -> counterweight position reference [m]: output rate limit" start="0.15" unit="m/s"/>
    <Float64 name="cog_shift.tracking_time" valueReference="27" causality="parameter" variability="fixed" initial="exact" description="COG shift: -gyro angle [rad] -> counterweight position reference [m]: anti-windup tracking time T_t (0: sqrt(T_i T_d), or T_i)" start="0.0" unit="s"/>
    <Float64 name="root_lever_arm" valueReference="28" causality="parameter" variability="fixed" initial="exact" description="lever arm from vertical root error to blade roll" start="28.62" unit="m"/>
    <Float64 name="gyro_angle_guard" valueReference="29" causality="parameter" variability="fixed" initial="exact" description="no precession rate that drives |gyro angle| beyond this" start="0.2617993877991494" unit="rad"/>
    <Float64 name="x_yaw_decoupling_corner" valueReference="30" causality="parameter" variability="fixed" initial="exact" description="corner of the x loop yaw decoupling [Hz] (0: off)" start="0.3"/>
    <Int32 name="cog_shift_input" valueReference="31" causality="parameter" variability="fixed" initial="exact" description="0: COG loop on the gyroscope angle (HMC); 1: on the root height" start="0"/>
    <Boolean name="error_in_hook_frame" valueReference="32" causality="parameter" variability="fixed" initial="exact" description="rotate the horizontal error into the hook frame by the blade yaw" start="true"/>
    <Float64 name="gyro_guard_braking_time" valueReference="33" causality="parameter" variability="fixed" initial="exact" description="gyroscope guard braking time T_b: |rate| towards a guard at most its distance / T_b (0: hard guard)" start="2.0" unit="s"/>
    <Float64 name="cog_shift_reference_corner" valueReference="34" causality="parameter" variability="fixed" initial="exact" description="COG-shift reference smoothing 1/(tau s + 1)^2, corner [Hz] (0: off)" start="0.5"/>
    <Float64 name="root_position_x" valueReference="40" causality="input" variability="continuous" description="measured root position x (G)" start="0.0" unit="m"/>
    <Float64 name="root_position_y" valueReference="41" causality="input" variability="continuous" description="measured root position y (G)" start="0.0" unit="m"/>
    <Float64 name="root_position_z" valueReference="42" causality="input" variability="continuous" description="measured root position z (G)" start="0.0" unit="m"/>
    <Float64 name="target_x" valueReference="43" causality="input" variability="continuous" description="hub target x (G)" start="0.0" unit="m"/>
    <Float64 name="target_y" valueReference="44" causality="input" variability="continuous" description="hub target y (G)" start="0.0" unit="m"/>
    <Float64 name="target_z" valueReference="45" causality="input" variability="continuous" description="hub target z (G)" start="0.0" unit="m"/>
    <Float64 name="blade_yaw" valueReference="46" causality="input" variability="continuous" description="measured blade yaw" start="0.0" unit="rad"/>
    <Float64 name="gyro_angle" valueReference="47" causality="input" variability="continuous" description="gyroscope precession angle" start="0.0" unit="rad"/>
    <Float64 name="gyro_rate" valueReference="48" causality="input" variability="continuous" description="gyroscope precession rate" start="0.0" unit="rad/s"/>
    <Float64 name="xy_stroke_x" valueReference="49" causality="input" variability="continuous" description="XY table stroke x^h" start="0.0" unit="m"/>
    <Float64 name="xy_stroke_y" valueReference="50" causality="input" variability="continuous" description="XY table stroke y^h" start="0.0" unit="m"/>
    <Float64 name="cog_shift_stroke" valueReference="51" causality="input" variability="continuous" description="COG counterweight stroke" start="0.0" unit="m"/>
    <Float64 name="xy_table_x" valueReference="60" causality="output" variability="continuous" initial="exact" description="XY table stroke reference x^h" start="0.0" unit="m"/>
    <Float64 name="xy_table_y" valueReference="61" causality="output" variability="continuous" initial="exact" description="XY table stroke reference y^h" start="0.0" unit="m"/>
    <Float64 name="gyro_rate_ref" valueReference="62" causality="output" variability="continuous" initial="exact" description="gyroscope precession-rate reference" start="0.0" unit="rad/s"/>
    <Float64 name="cog_shift_ref" valueReference="63" causality="output" variability="continuous" initial="exact" description="COG counterweight position reference" start="0.0" unit="m"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="60"/>
    <Output valueReference="61"/>
    <Output valueReference="62"/>
    <Output valueReference="63"/>
  </ModelStructure>
</fmiModelDescription>
