<?xml version="1.0" encoding="UTF-8"?>
<!-- Test FMU of tests/fmu_controller.rs (FMI 3.0): y = u after sleeping `stall` seconds in every fmi3DoStep;
     mode 1: every second step is fmi3Discard, mode 2: terminateSimulation in the first step. -->
<fmiModelDescription fmiVersion="3.0" modelName="stall" instantiationToken="{6e2f1a9c-4b7d-4c21-9f0e-3d8a5b6c7e12}">
  <CoSimulation modelIdentifier="stall" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0.0" stopTime="1.0" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="4" causality="independent" variability="continuous"/>
    <Float64 name="stall" valueReference="0" causality="parameter" variability="fixed" initial="exact" start="0.0"/>
    <Int32 name="mode" valueReference="3" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="u" valueReference="1" causality="input" variability="continuous" start="0.0"/>
    <Float64 name="y" valueReference="2" causality="output" variability="continuous" initial="exact" start="0.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
