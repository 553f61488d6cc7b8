<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the Rust variable tables by the gen-model-description binary. Do not edit. -->
<fmiModelDescription fmiVersion="2.0" modelName="Network1D" guid="{4e7a1d2c-0b1d-4c55-9a3e-00892a5af600}" description="A tree of 1D vessels (tube law, friction, momentum-flux coefficient) with junctions (mass conserved, total pressure continuous), a prescribed root inflow and three-element Windkessel outlets, solved implicitly as one system" version="0.1.0" author="artery-cosim developers" generationTool="artery-cosim 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Network1D" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/><DisplayUnit name="ms" factor="1000.0"/></Unit>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="cm" factor="100.0"/><DisplayUnit name="mm" factor="1000.0"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/><DisplayUnit name="mmHg" factor="0.007500615758456563"/><DisplayUnit name="kPa" factor="0.001"/></Unit>
    <Unit name="m3/s"><BaseUnit m="3" s="-1"/><DisplayUnit name="ml/s" factor="1000000.0"/><DisplayUnit name="l/min" factor="60000.0"/></Unit>
    <Unit name="Pa.s/m3"><BaseUnit kg="1" m="-4" s="-1"/><DisplayUnit name="mmHg.s/ml" factor="7.500615758456563e-9"/></Unit>
    <Unit name="m3/Pa"><BaseUnit kg="-1" m="4" s="2"/><DisplayUnit name="ml/mmHg" factor="133322387.41500002"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/><DisplayUnit name="g/cm3" factor="0.001"/></Unit>
    <Unit name="Pa.s"><BaseUnit kg="1" m="-1" s="-1"/><DisplayUnit name="cP" factor="1000.0"/><DisplayUnit name="P" factor="10.0"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Valve openings and closings, step rejections and Newton trouble, a run summary at fmi2Terminate"/>
    <Category name="logStatusWarning" description="Warnings: input derivatives of order 2 or higher, which are ignored (only first-order ones are used); a defined fmi2SetupExperiment tolerance that is not &gt; 0, which is ignored"/>
    <Category name="logStatusDiscard" description="Steps that could not be completed"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="33.0" stepSize="0.0005"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="Q_in" valueReference="0" causality="input" variability="continuous" description="Root inflow, used with inflow = 0 (held over a communication step)">
      <Real start="0.0" unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="aorta.P_in" valueReference="1" causality="output" variability="continuous" description="Pressure at the inlet">
      <Real unit="Pa" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="aorta.P_mid" valueReference="2" causality="output" variability="continuous" description="Pressure at mid-length">
      <Real unit="Pa" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="aorta.P_out" valueReference="3" causality="output" variability="continuous" description="Pressure at the outlet">
      <Real unit="Pa" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="aorta.Q_in" valueReference="4" causality="output" variability="continuous" description="Inlet flow (flux of the discrete mass balance)">
      <Real unit="m3/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="aorta.Q_mid" valueReference="5" causality="output" variability="continuous" description="Flow pi R^2 u at mid-length">
      <Real unit="m3/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="aorta.Q_out" valueReference="6" causality="output" variability="continuous" description="Outlet flow">
      <Real unit="m3/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="aorta.r_mid" valueReference="7" causality="output" variability="continuous" description="Radius at mid-length">
      <Real unit="m" nominal="0.01"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="aorta.r_out" valueReference="8" causality="output" variability="continuous" description="Radius at the outlet">
      <Real unit="m" nominal="0.01"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="iliac_1.P_in" valueReference="9" causality="output" variability="continuous" description="Pressure at the inlet">
      <Real unit="Pa" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="iliac_1.P_mid" valueReference="10" causality="output" variability="continuous" description="Pressure at mid-length">
      <Real unit="Pa" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="iliac_1.P_out" valueReference="11" causality="output" variability="continuous" description="Pressure at the outlet">
      <Real unit="Pa" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="iliac_1.Q_in" valueReference="12" causality="output" variability="continuous" description="Inlet flow (flux of the discrete mass balance)">
      <Real unit="m3/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="iliac_1.Q_mid" valueReference="13" causality="output" variability="continuous" description="Flow pi R^2 u at mid-length">
      <Real unit="m3/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="iliac_1.Q_out" valueReference="14" causality="output" variability="continuous" description="Outlet flow">
      <Real unit="m3/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="iliac_1.r_mid" valueReference="15" causality="output" variability="continuous" description="Radius at mid-length">
      <Real unit="m" nominal="0.01"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="iliac_1.r_out" valueReference="16" causality="output" variability="continuous" description="Radius at the outlet">
      <Real unit="m" nominal="0.01"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="iliac_2.P_in" valueReference="17" causality="output" variability="continuous" description="Pressure at the inlet">
      <Real unit="Pa" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="iliac_2.P_mid" valueReference="18" causality="output" variability="continuous" description="Pressure at mid-length">
      <Real unit="Pa" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="iliac_2.P_out" valueReference="19" causality="output" variability="continuous" description="Pressure at the outlet">
      <Real unit="Pa" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="iliac_2.Q_in" valueReference="20" causality="output" variability="continuous" description="Inlet flow (flux of the discrete mass balance)">
      <Real unit="m3/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="iliac_2.Q_mid" valueReference="21" causality="output" variability="continuous" description="Flow pi R^2 u at mid-length">
      <Real unit="m3/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="iliac_2.Q_out" valueReference="22" causality="output" variability="continuous" description="Outlet flow">
      <Real unit="m3/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="iliac_2.r_mid" valueReference="23" causality="output" variability="continuous" description="Radius at mid-length">
      <Real unit="m" nominal="0.01"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="iliac_2.r_out" valueReference="24" causality="output" variability="continuous" description="Radius at the outlet">
      <Real unit="m" nominal="0.01"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="rho" valueReference="25" causality="parameter" variability="fixed" description="Blood density">
      <Real start="1060.0" unit="kg/m3"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="mu" valueReference="26" causality="parameter" variability="fixed" description="Blood viscosity">
      <Real start="0.004" unit="Pa.s"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="zeta" valueReference="27" causality="parameter" variability="fixed" description="Velocity-profile order of the friction -2 (zeta + 2) pi mu U">
      <Real start="9.0" unit="1"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="alpha" valueReference="28" causality="parameter" variability="fixed" description="Momentum-flux coefficient, in [1, 4/3]">
      <Real start="1.0" unit="1"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="P_dia" valueReference="29" causality="parameter" variability="fixed" description="Diastolic pressure: the tube law&apos;s reference and the initial pressure">
      <Real start="9466.0" unit="Pa"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="dt" valueReference="30" causality="parameter" variability="fixed" description="The network&apos;s time step (a communication step is a whole number of them)">
      <Real start="0.0005" unit="s"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="aorta.L" valueReference="31" causality="parameter" variability="fixed" description="Length">
      <Real start="0.086" unit="m"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="aorta.r_d" valueReference="32" causality="parameter" variability="fixed" description="Radius at P_dia">
      <Real start="0.0086" unit="m"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="aorta.E" valueReference="33" causality="parameter" variability="fixed" description="Young&apos;s modulus of the wall">
      <Real start="500000.0" unit="Pa"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="aorta.h" valueReference="34" causality="parameter" variability="fixed" description="Wall thickness">
      <Real start="0.001032" unit="m"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="iliac_1.L" valueReference="35" causality="parameter" variability="fixed" description="Length">
      <Real start="0.085" unit="m"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="iliac_1.r_d" valueReference="36" causality="parameter" variability="fixed" description="Radius at P_dia">
      <Real start="0.006" unit="m"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="iliac_1.E" valueReference="37" causality="parameter" variability="fixed" description="Young&apos;s modulus of the wall">
      <Real start="700000.0" unit="Pa"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="iliac_1.h" valueReference="38" causality="parameter" variability="fixed" description="Wall thickness">
      <Real start="0.00072" unit="m"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="iliac_1.R1" valueReference="39" causality="parameter" variability="fixed" description="Outlet Windkessel: proximal resistance">
      <Real start="68123000.0" unit="Pa.s/m3"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="iliac_1.C" valueReference="40" causality="parameter" variability="fixed" description="Outlet Windkessel: compliance">
      <Real start="3.6664e-10" unit="m3/Pa"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="iliac_1.R2" valueReference="41" causality="parameter" variability="fixed" description="Outlet Windkessel: distal resistance">
      <Real start="3101300000.0" unit="Pa.s/m3"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="iliac_1.p_out" valueReference="42" causality="parameter" variability="fixed" description="Outlet Windkessel: outflow pressure">
      <Real start="0.0" unit="Pa"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="iliac_2.L" valueReference="43" causality="parameter" variability="fixed" description="Length">
      <Real start="0.085" unit="m"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="iliac_2.r_d" valueReference="44" causality="parameter" variability="fixed" description="Radius at P_dia">
      <Real start="0.006" unit="m"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="iliac_2.E" valueReference="45" causality="parameter" variability="fixed" description="Young&apos;s modulus of the wall">
      <Real start="700000.0" unit="Pa"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="iliac_2.h" valueReference="46" causality="parameter" variability="fixed" description="Wall thickness">
      <Real start="0.00072" unit="m"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="iliac_2.R1" valueReference="47" causality="parameter" variability="fixed" description="Outlet Windkessel: proximal resistance">
      <Real start="68123000.0" unit="Pa.s/m3"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="iliac_2.C" valueReference="48" causality="parameter" variability="fixed" description="Outlet Windkessel: compliance">
      <Real start="3.6664e-10" unit="m3/Pa"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="iliac_2.R2" valueReference="49" causality="parameter" variability="fixed" description="Outlet Windkessel: distal resistance">
      <Real start="3101300000.0" unit="Pa.s/m3"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="iliac_2.p_out" valueReference="50" causality="parameter" variability="fixed" description="Outlet Windkessel: outflow pressure">
      <Real start="0.0" unit="Pa"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="inflow" valueReference="0" causality="parameter" variability="fixed" description="1: the network file&apos;s inflow; 0: the input Q_in">
      <Integer start="1" min="0"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="aorta.n_cells" valueReference="1" causality="parameter" variability="fixed" description="Number of grid cells of the vessel">
      <Integer start="12" min="0"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="iliac_1.n_cells" valueReference="2" causality="parameter" variability="fixed" description="Number of grid cells of the vessel">
      <Integer start="12" min="0"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="iliac_2.n_cells" valueReference="3" causality="parameter" variability="fixed" description="Number of grid cells of the vessel">
      <Integer start="12" min="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
