<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the Rust variable tables by the gen-model-description binary. Do not edit. -->
<fmiModelDescription fmiVersion="2.0" modelName="Windkessel" guid="{cf16c1fe-c582-4bff-9f10-adf24e9f37eb}" description="Prescribed periodic inlet pressure and three-element Windkessel outlet: a drop-in replacement for the Circulation0D side" version="0.1.0" author="artery-cosim developers" generationTool="artery-cosim 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Windkessel" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="1" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/><DisplayUnit name="ms" factor="1000.0"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/><DisplayUnit name="mmHg" factor="0.007500615758456563"/><DisplayUnit name="kPa" factor="0.001"/></Unit>
    <Unit name="m3"><BaseUnit m="3"/><DisplayUnit name="ml" factor="1000000.0"/><DisplayUnit name="l" factor="1000.0"/></Unit>
    <Unit name="m3/s"><BaseUnit m="3" s="-1"/><DisplayUnit name="ml/s" factor="1000000.0"/><DisplayUnit name="l/min" factor="60000.0"/></Unit>
    <Unit name="Pa.s/m3"><BaseUnit kg="1" m="-4" s="-1"/><DisplayUnit name="mmHg.s/ml" factor="7.500615758456563e-9"/></Unit>
    <Unit name="m3/Pa"><BaseUnit kg="-1" m="4" s="2"/><DisplayUnit name="ml/mmHg" factor="133322387.41500002"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Valve openings and closings, step rejections and Newton trouble, a run summary at fmi2Terminate"/>
    <Category name="logStatusWarning" description="Warnings: input derivatives of order 2 or higher, which are ignored (only first-order ones are used); a defined fmi2SetupExperiment tolerance that is not &gt; 0, which is ignored"/>
    <Category name="logStatusDiscard" description="Steps that could not be completed"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="8.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="Q_u" valueReference="0" causality="input" variability="continuous" description="Inlet flow reported by the partner (not used by the model; integrated into V_in)">
      <Real start="0.0" unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="p_d" valueReference="1" causality="input" variability="continuous" description="Outlet pressure of the partner, driving the three-element Windkessel">
      <Real start="10665.7909932" unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="p_u" valueReference="2" causality="output" variability="continuous" description="Prescribed periodic inlet pressure: p_dia + (p_sys - p_dia) sin^2(pi t&apos;/t_s) in systole, p_dia in diastole">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="Q_d" valueReference="3" causality="output" variability="continuous" description="Flow into the Windkessel (p_d - P_c)/R_c, with p_d at the end of the last step">
      <Real unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="P_c" valueReference="4" causality="output" variability="continuous" description="Pressure of the Windkessel compliance C">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="Q_p" valueReference="5" causality="output" variability="continuous" description="Peripheral flow (P_c - p_out)/R_p">
      <Real unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="V_in" valueReference="6" causality="output" variability="continuous" description="Time integral of the input Q_u since the start (diagnostic)">
      <Real unit="m3" displayUnit="ml" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="p_sys" valueReference="7" causality="parameter" variability="fixed" description="Peak (systolic) inlet pressure">
      <Real start="15998.6864898" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="p_dia" valueReference="8" causality="parameter" variability="fixed" description="Diastolic inlet pressure">
      <Real start="10665.7909932" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="t_s" valueReference="9" causality="parameter" variability="fixed" description="Duration of the systolic pulse">
      <Real start="0.3" unit="s"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="t_c" valueReference="10" causality="parameter" variability="fixed" description="Period of the inlet pressure (cardiac cycle)">
      <Real start="0.8" unit="s"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="R_c" valueReference="11" causality="parameter" variability="fixed" description="Characteristic resistance of the Windkessel">
      <Real start="6666119.370750002" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="C" valueReference="12" causality="parameter" variability="fixed" description="Compliance of the Windkessel">
      <Real start="1.1250923637684845e-8" unit="m3/Pa" displayUnit="ml/mmHg"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="R_p" valueReference="13" causality="parameter" variability="fixed" description="Peripheral resistance of the Windkessel">
      <Real start="139988506.78575003" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="p_out" valueReference="14" causality="parameter" variability="fixed" description="Pressure downstream of R_p (venous)">
      <Real start="0.0" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="P_c0" valueReference="15" causality="parameter" variability="fixed" description="Initial pressure of the compliance C">
      <Real start="10665.7909932" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="p_d_max" valueReference="16" causality="parameter" variability="fixed" description="Plausibility limit: a step with input p_d above it is refused (fmi2Discard)">
      <Real start="53328.954966000005" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
