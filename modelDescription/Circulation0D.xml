<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the Rust variable tables by the gen-model-description binary. Do not edit. -->
<fmiModelDescription fmiVersion="2.0" modelName="Circulation0D" guid="{2b9e6c3f-5d41-4a8e-9c17-0d5e3a7c1001}" description="Six-compartment closed-loop lumped circulation with two beating ventricles (Avanzolini-type topology), coupled at the descending aorta" version="0.1.0" author="artery-cosim developers" generationTool="artery-cosim 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Circulation0D" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="1" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/><DisplayUnit name="ms" factor="1000.0"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/><DisplayUnit name="mmHg" factor="0.007500615758456563"/><DisplayUnit name="kPa" factor="0.001"/></Unit>
    <Unit name="m3"><BaseUnit m="3"/><DisplayUnit name="ml" factor="1000000.0"/><DisplayUnit name="l" factor="1000.0"/></Unit>
    <Unit name="m3/s"><BaseUnit m="3" s="-1"/><DisplayUnit name="ml/s" factor="1000000.0"/><DisplayUnit name="l/min" factor="60000.0"/></Unit>
    <Unit name="Pa.s/m3"><BaseUnit kg="1" m="-4" s="-1"/><DisplayUnit name="mmHg.s/ml" factor="7.500615758456563e-9"/></Unit>
    <Unit name="m3/Pa"><BaseUnit kg="-1" m="4" s="2"/><DisplayUnit name="ml/mmHg" factor="133322387.41500002"/></Unit>
    <Unit name="Pa.s2/m3"><BaseUnit kg="1" m="-4"/><DisplayUnit name="mmHg.s2/ml" factor="7.500615758456563e-9"/></Unit>
    <Unit name="Pa/m3"><BaseUnit kg="1" m="-4" s="-2"/><DisplayUnit name="mmHg/ml" factor="7.500615758456563e-9"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Valve openings and closings, step rejections and Newton trouble, a run summary at fmi2Terminate"/>
    <Category name="logStatusWarning" description="Warnings: input derivatives of order 2 or higher, which are ignored (only first-order ones are used)"/>
    <Category name="logStatusDiscard" description="Steps that could not be completed"/>
    <Category name="logStatusError" description="Errors (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="8.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="Q_u" valueReference="0" causality="input" variability="continuous" description="Inlet flow of the 1D segment (coupled mode, eq. 5.1)">
      <Real start="7.69444661543e-5" unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="p_d" valueReference="1" causality="input" variability="continuous" description="Outlet pressure of the 1D segment (coupled mode, eq. 5.2)">
      <Real start="10528.3197528905" unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="p_u" valueReference="2" causality="output" variability="continuous" description="Thoracic aortic pressure x3, inlet pressure of the 1D segment">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="Q_d" valueReference="3" causality="output" variability="continuous" description="Flow x4 through L2, outlet flow of the 1D segment">
      <Real unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="p_ao" valueReference="4" causality="output" variability="continuous" description="Aortic root pressure x1">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="p_lv" valueReference="5" causality="output" variability="continuous" description="Left ventricular pressure (4.3)">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="V_lv" valueReference="6" causality="output" variability="continuous" description="Left ventricular volume x12">
      <Real unit="m3" displayUnit="ml" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="p_rv" valueReference="7" causality="output" variability="continuous" description="Right ventricular pressure (4.3)">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="V_rv" valueReference="8" causality="output" variability="continuous" description="Right ventricular volume x6">
      <Real unit="m3" displayUnit="ml" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="p_sv" valueReference="9" causality="output" variability="continuous" description="Systemic venous pressure x5">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="p_pa" valueReference="10" causality="output" variability="continuous" description="Pulmonary arterial pressure x7">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="p_pv" valueReference="11" causality="output" variability="continuous" description="Pulmonary venous pressure x11">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="Q_ao" valueReference="12" causality="output" variability="continuous" description="Aortic valve flow">
      <Real unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="Q_mv" valueReference="13" causality="output" variability="continuous" description="Mitral valve flow">
      <Real unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="V_total" valueReference="14" causality="output" variability="continuous" description="Blood volume C1 x1 + C2 x3 + C3 x5 + C4 x7 + C5 x9 + C6 x11 + x6 + x12 (invariant standalone)">
      <Real unit="m3" displayUnit="ml" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="R1" valueReference="15" causality="parameter" variability="fixed" description="Aortic root (characteristic) resistance, with R_l in series after the aortic valve">
      <Real start="799934.3244900001" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="R2" valueReference="16" causality="parameter" variability="fixed" description="Resistance of the proximal aorta (with L1)">
      <Real start="5332895.496600001" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="R3" valueReference="17" causality="parameter" variability="fixed" description="Systemic peripheral resistance (with L2)">
      <Real start="130655939.66670002" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="R4" valueReference="18" causality="parameter" variability="fixed" description="Tricuspid valve resistance">
      <Real start="666611.9370750001" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="R5" valueReference="19" causality="parameter" variability="fixed" description="Pulmonary valve resistance, with R_r">
      <Real start="666611.9370750001" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="R6" valueReference="20" causality="parameter" variability="fixed" description="Pulmonary arterial resistance (with L3)">
      <Real start="8665955.181975001" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="R7" valueReference="21" causality="parameter" variability="fixed" description="Pulmonary peripheral resistance (with L4)">
      <Real start="2666447.7483000006" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="R8" valueReference="22" causality="parameter" variability="fixed" description="Mitral valve resistance">
      <Real start="666611.9370750001" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="R_l" valueReference="23" causality="parameter" variability="fixed" description="Left ventricular internal (ejection) resistance R in (4.3)">
      <Real start="39996716.22450001" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="R_r" valueReference="24" causality="parameter" variability="fixed" description="Right ventricular internal (ejection) resistance">
      <Real start="666611.9370750001" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="C1" valueReference="25" causality="parameter" variability="fixed" description="Aortic root compliance">
      <Real start="2.2501847275369688e-9" unit="m3/Pa" displayUnit="ml/mmHg"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="C2" valueReference="26" causality="parameter" variability="fixed" description="Thoracic aorta compliance">
      <Real start="8.25067733430222e-9" unit="m3/Pa" displayUnit="ml/mmHg"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="C3" valueReference="27" causality="parameter" variability="fixed" description="Systemic venous compliance">
      <Real start="3.7503078792282814e-7" unit="m3/Pa" displayUnit="ml/mmHg"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="C4" valueReference="28" causality="parameter" variability="fixed" description="Pulmonary arterial compliance">
      <Real start="2.4001970427061005e-8" unit="m3/Pa" displayUnit="ml/mmHg"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="C5" valueReference="29" causality="parameter" variability="fixed" description="Pulmonary capillary compliance">
      <Real start="3.7503078792282816e-8" unit="m3/Pa" displayUnit="ml/mmHg"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="C6" valueReference="30" causality="parameter" variability="fixed" description="Pulmonary venous compliance">
      <Real start="1.1250923637684845e-7" unit="m3/Pa" displayUnit="ml/mmHg"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="L1" valueReference="31" causality="parameter" variability="fixed" description="Inertance of the proximal aorta">
      <Real start="133322.38741500003" unit="Pa.s2/m3" displayUnit="mmHg.s2/ml"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="L2" valueReference="32" causality="parameter" variability="fixed" description="Inertance of the systemic arteries">
      <Real start="666611.9370750001" unit="Pa.s2/m3" displayUnit="mmHg.s2/ml"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="L3" valueReference="33" causality="parameter" variability="fixed" description="Inertance of the pulmonary arteries">
      <Real start="66661.19370750002" unit="Pa.s2/m3" displayUnit="mmHg.s2/ml"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="L4" valueReference="34" causality="parameter" variability="fixed" description="Inertance of the pulmonary circulation">
      <Real start="66661.19370750002" unit="Pa.s2/m3" displayUnit="mmHg.s2/ml"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="U0_l" valueReference="35" causality="parameter" variability="fixed" description="Left ventricular isovolumic pressure amplitude U0 (4.3)">
      <Real start="0.0" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="Es_l" valueReference="36" causality="parameter" variability="fixed" description="Left ventricular systolic elastance increment Es">
      <Real start="559954027.1430001" unit="Pa/m3" displayUnit="mmHg/ml"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="Ed_l" valueReference="37" causality="parameter" variability="fixed" description="Left ventricular diastolic elastance Ed">
      <Real start="9332567.119050002" unit="Pa/m3" displayUnit="mmHg/ml"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="V0_l" valueReference="38" causality="parameter" variability="fixed" description="Left ventricular reference volume V0">
      <Real start="9.999999999999999e-6" unit="m3" displayUnit="ml"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="U0_r" valueReference="39" causality="parameter" variability="fixed" description="Right ventricular isovolumic pressure amplitude U0">
      <Real start="0.0" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="Es_r" valueReference="40" causality="parameter" variability="fixed" description="Right ventricular systolic elastance increment Es">
      <Real start="66661193.70750001" unit="Pa/m3" displayUnit="mmHg/ml"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="Ed_r" valueReference="41" causality="parameter" variability="fixed" description="Right ventricular diastolic elastance Ed">
      <Real start="3999671.6224500006" unit="Pa/m3" displayUnit="mmHg/ml"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="V0_r" valueReference="42" causality="parameter" variability="fixed" description="Right ventricular reference volume V0">
      <Real start="1.4999999999999999e-5" unit="m3" displayUnit="ml"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="t_s" valueReference="43" causality="parameter" variability="fixed" description="Duration of systole">
      <Real start="0.4" unit="s"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="t_c" valueReference="44" causality="parameter" variability="fixed" description="Cardiac period">
      <Real start="0.8" unit="s"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="dt_max" valueReference="45" causality="parameter" variability="fixed" description="Largest internal integration step">
      <Real start="0.0001" unit="s" displayUnit="ms"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="x1_0" valueReference="46" causality="parameter" variability="fixed" description="Initial aortic root pressure x1(0)">
      <Real start="10615.20702800058" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="x2_0" valueReference="47" causality="parameter" variability="fixed" description="Initial flow x2(0) through L1">
      <Real start="1.66013716418e-5" unit="m3/s" displayUnit="ml/s"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="x3_0" valueReference="48" causality="parameter" variability="fixed" description="Initial thoracic aortic pressure x3(0)">
      <Real start="10528.3197528905" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="x4_0" valueReference="49" causality="parameter" variability="fixed" description="Initial flow x4(0) through L2">
      <Real start="7.69444661543e-5" unit="m3/s" displayUnit="ml/s"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="x5_0" valueReference="50" causality="parameter" variability="fixed" description="Initial systemic venous pressure x5(0)">
      <Real start="513.0086934078325" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="x6_0" valueReference="51" causality="parameter" variability="fixed" description="Initial right ventricular volume x6(0)">
      <Real start="0.0001364172458196" unit="m3" displayUnit="ml"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="x7_0" valueReference="52" causality="parameter" variability="fixed" description="Initial pulmonary arterial pressure x7(0)">
      <Real start="1378.3367955549527" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="x8_0" valueReference="53" causality="parameter" variability="fixed" description="Initial flow x8(0) through L3">
      <Real start="2.6381064500699998e-5" unit="m3/s" displayUnit="ml/s"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="x9_0" valueReference="54" causality="parameter" variability="fixed" description="Initial pulmonary capillary pressure x9(0)">
      <Real start="1156.8169138403478" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="x10_0" valueReference="55" causality="parameter" variability="fixed" description="Initial flow x10(0) through L4">
      <Real start="3.4050417413399995e-5" unit="m3/s" displayUnit="ml/s"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="x11_0" valueReference="56" causality="parameter" variability="fixed" description="Initial pulmonary venous pressure x11(0)">
      <Real start="1075.3429374656735" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="x12_0" valueReference="57" causality="parameter" variability="fixed" description="Initial left ventricular volume x12(0)">
      <Real start="0.0001238192789435" unit="m3" displayUnit="ml"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="coupled" valueReference="0" causality="parameter" variability="fixed" description="true: inputs Q_u, p_d replace the C2 and L2 equations (5.1)-(5.2); false: standalone closed loop">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="x1" valueReference="58" causality="local" variability="continuous" description="State x1: aortic root pressure (C1); restarted by the parameter x1_0">
      <Real unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="x2" valueReference="59" causality="local" variability="continuous" description="State x2: flow through L1; restarted by the parameter x2_0">
      <Real unit="m3/s" displayUnit="ml/s"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="x3" valueReference="60" causality="local" variability="continuous" description="State x3: thoracic aortic pressure (C2), = p_u; restarted by the parameter x3_0">
      <Real unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="x4" valueReference="61" causality="local" variability="continuous" description="State x4: flow through L2, = Q_d; restarted by the parameter x4_0">
      <Real unit="m3/s" displayUnit="ml/s"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="x5" valueReference="62" causality="local" variability="continuous" description="State x5: systemic venous pressure (C3); restarted by the parameter x5_0">
      <Real unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="x6" valueReference="63" causality="local" variability="continuous" description="State x6: right ventricular volume; restarted by the parameter x6_0">
      <Real unit="m3" displayUnit="ml"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="x7" valueReference="64" causality="local" variability="continuous" description="State x7: pulmonary arterial pressure (C4); restarted by the parameter x7_0">
      <Real unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="x8" valueReference="65" causality="local" variability="continuous" description="State x8: flow through L3; restarted by the parameter x8_0">
      <Real unit="m3/s" displayUnit="ml/s"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="x9" valueReference="66" causality="local" variability="continuous" description="State x9: pulmonary capillary pressure (C5); restarted by the parameter x9_0">
      <Real unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="x10" valueReference="67" causality="local" variability="continuous" description="State x10: flow through L4; restarted by the parameter x10_0">
      <Real unit="m3/s" displayUnit="ml/s"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="x11" valueReference="68" causality="local" variability="continuous" description="State x11: pulmonary venous pressure (C6); restarted by the parameter x11_0">
      <Real unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="x12" valueReference="69" causality="local" variability="continuous" description="State x12: left ventricular volume; restarted by the parameter x12_0">
      <Real unit="m3" displayUnit="ml"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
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
    </Outputs>
    <InitialUnknowns>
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
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
