<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated from the Rust variable tables by the gen-model-description binary. Do not edit. -->
<fmiModelDescription fmiVersion="2.0" modelName="Artery1D" guid="{8d4f0b6e-1a2c-4e7d-b3f5-a17e41d00001}" description="Quasi-1D segment of the descending aorta with a nonlinear Zhou-Fung membrane wall moving radially and axially" version="0.1.0" author="artery-cosim developers" generationTool="artery-cosim 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Artery1D" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="1" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/><DisplayUnit name="ms" factor="1000.0"/></Unit>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="cm" factor="100.0"/><DisplayUnit name="mm" factor="1000.0"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="cm/s" factor="100.0"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/><DisplayUnit name="mmHg" factor="0.007500615758456563"/><DisplayUnit name="kPa" factor="0.001"/></Unit>
    <Unit name="m3"><BaseUnit m="3"/><DisplayUnit name="ml" factor="1000000.0"/><DisplayUnit name="l" factor="1000.0"/></Unit>
    <Unit name="m3/s"><BaseUnit m="3" s="-1"/><DisplayUnit name="ml/s" factor="1000000.0"/><DisplayUnit name="l/min" factor="60000.0"/></Unit>
    <Unit name="Pa.s/m3"><BaseUnit kg="1" m="-4" s="-1"/><DisplayUnit name="mmHg.s/ml" factor="7.500615758456563e-9"/></Unit>
    <Unit name="m3/Pa"><BaseUnit kg="-1" m="4" s="2"/><DisplayUnit name="ml/mmHg" factor="133322387.41500002"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/><DisplayUnit name="dyn/cm" factor="1000.0"/></Unit>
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
  <DefaultExperiment startTime="0.0" stopTime="8.0" stepSize="0.0001"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="p_u" valueReference="0" causality="input" variability="continuous" description="Inlet pressure from the 0D side (x3): total pressure p + rho u^2/2 of an inflow, transmural pressure of an outflow">
      <Real start="12665.626804425001" unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="Q_d" valueReference="1" causality="input" variability="continuous" description="Outlet volume flow (from the 0D side, x4); unused with outlet = 1 (Windkessel)">
      <Real start="0.0" unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="Q_in" valueReference="2" causality="input" variability="continuous" description="Prescribed inlet volume flow with inlet = 1 (imposed weakly, the inlet half cell&apos;s influx exactly); unused with inlet = 0">
      <Real start="0.0" unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="Q_u" valueReference="3" causality="output" variability="continuous" description="Inlet volume flow pi R^2 u at x = 0">
      <Real unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="p_d" valueReference="4" causality="output" variability="continuous" description="Outlet transmural pressure at x = L">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="u_mid" valueReference="5" causality="output" variability="continuous" description="Axial velocity at x = L/2">
      <Real unit="m/s" displayUnit="cm/s" nominal="0.1"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="p_mid" valueReference="6" causality="output" variability="continuous" description="Transmural pressure at x = L/2">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="R_mid" valueReference="7" causality="output" variability="continuous" description="Wall radius at x = L/2">
      <Real unit="m" displayUnit="cm" nominal="0.01"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="S_mid" valueReference="8" causality="output" variability="continuous" description="Undeformed axial coordinate of the wall point now at x = L/2">
      <Real unit="m" displayUnit="cm" nominal="0.01"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="V_segment" valueReference="9" causality="output" variability="continuous" description="Blood volume of the segment">
      <Real unit="m3" displayUnit="ml" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="p_0" valueReference="10" causality="output" variability="continuous" description="Transmural pressure at the inlet node x = 0 (the partner&apos;s pressure with inlet = 1)">
      <Real unit="Pa" displayUnit="mmHg" nominal="10000.0"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="Q_out" valueReference="11" causality="output" variability="continuous" description="Outlet volume flow of the last step: Q_d, or the Windkessel&apos;s with outlet = 1">
      <Real unit="m3/s" displayUnit="ml/s" nominal="0.0001"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="c0" valueReference="12" causality="parameter" variability="fixed" description="Zhou-Fung stiffness c0 of the wall (strain energy per unit area), 2e5 dyn/cm in the paper">
      <Real start="200.0" unit="N/m" displayUnit="dyn/cm"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="c1" valueReference="13" causality="parameter" variability="fixed" description="Zhou-Fung axial coefficient c1">
      <Real start="0.38" unit="1"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="c2" valueReference="14" causality="parameter" variability="fixed" description="Zhou-Fung circumferential coefficient c2">
      <Real start="0.26" unit="1"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="c3" valueReference="15" causality="parameter" variability="fixed" description="Zhou-Fung coupling coefficient c3 (c1 c2 &gt; c3^2)">
      <Real start="0.046" unit="1"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="R_star" valueReference="16" causality="parameter" variability="fixed" description="Radius R* at zero transmural pressure">
      <Real start="0.008" unit="m" displayUnit="cm"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="L" valueReference="17" causality="parameter" variability="fixed" description="Length L of the segment">
      <Real start="0.08" unit="m" displayUnit="cm"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="L_star" valueReference="18" causality="parameter" variability="fixed" description="Undeformed length L* of the wall (S(L) = L*; L* &lt; L is an axial prestretch)">
      <Real start="0.08" unit="m" displayUnit="cm"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="rho" valueReference="19" causality="parameter" variability="fixed" description="Blood density">
      <Real start="1050.0" unit="kg/m3" displayUnit="g/cm3"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="mu" valueReference="20" causality="parameter" variability="fixed" description="Blood viscosity (0: inviscid, as in the paper)">
      <Real start="0.0" unit="Pa.s" displayUnit="P"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="dt_max" valueReference="21" causality="parameter" variability="fixed" description="Largest internal time step">
      <Real start="0.0001" unit="s" displayUnit="ms"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="c_s" valueReference="22" causality="parameter" variability="fixed" description="Stent stiffness c_s of (7.1); while it is not set it follows c0 (no stent)">
      <Real start="200.0" unit="N/m" displayUnit="dyn/cm"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="x_star" valueReference="23" causality="parameter" variability="fixed" description="Centre x* of the stent">
      <Real start="0.04" unit="m" displayUnit="cm"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="sigma" valueReference="24" causality="parameter" variability="fixed" description="Half-length sigma of the stent">
      <Real start="0.01" unit="m" displayUnit="cm"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="input_ramp" valueReference="25" causality="parameter" variability="fixed" description="Within a communication step the inputs move linearly from their previous values to the new ones over min(input_ramp, h); 0: held constant. Equal to holding them for h &lt;= dt_max. An input given a derivative (fmi2SetRealInputDerivatives) follows u + u&apos; s over the step instead">
      <Real start="1.0" unit="s" displayUnit="ms"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="rtol" valueReference="26" causality="parameter" variability="fixed" description="Relative tolerance of the error-controlled internal time stepping (variable-step BDF2, local error estimated from the predictor, dt_max the largest step); 0: fixed internal steps of dt_max, as in the paper. While it is not set, the tolerance of fmi2SetupExperiment is used when the importer gives one">
      <Real start="0.0" unit="1"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="atol" valueReference="27" causality="parameter" variability="fixed" description="Absolute tolerance of the error control in the solver&apos;s units (velocity in sqrt(c0/(rho R_star)), pressure in c0/R_star, R and S in R_star); 0: equal to rtol">
      <Real start="0.0" unit="1"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="eta_w" valueReference="28" causality="parameter" variability="fixed" description="Kelvin-Voigt wall viscosity: the circumferential tension gets eta_w c0 dlambda2/dt (0: elastic wall, as in the paper; 1e-4 s stabilises stented segments coupled to a reflecting outlet)">
      <Real start="0.0" unit="s" displayUnit="ms"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="E" valueReference="29" causality="parameter" variability="fixed" description="Tube law (wall_law = 1): Young&apos;s modulus E of the wall">
      <Real start="400000.0" unit="Pa"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="h" valueReference="30" causality="parameter" variability="fixed" description="Tube law: wall thickness h">
      <Real start="0.0015" unit="m" displayUnit="mm"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="r_d" valueReference="31" causality="parameter" variability="fixed" description="Tube law: radius r_d at the pressure P_dia (A_d = pi r_d^2)">
      <Real start="0.01" unit="m" displayUnit="mm"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="P_dia" valueReference="32" causality="parameter" variability="fixed" description="Tube law: the reference (diastolic) pressure P_d of the tube law">
      <Real start="0.0" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="zeta" valueReference="33" causality="parameter" variability="fixed" description="Tube law: velocity-profile order zeta of the friction -2 (zeta + 2) pi mu U (2: Poiseuille, the membrane&apos;s)">
      <Real start="2.0" unit="1"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="alpha" valueReference="34" causality="parameter" variability="fixed" description="Tube law: momentum-flux (Coriolis) coefficient alpha, in [1, 4/3] (1: flat profile; docs/benchmark.md)">
      <Real start="1.0" unit="1"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="R1" valueReference="35" causality="parameter" variability="fixed" description="Outlet Windkessel (outlet = 1): proximal resistance R1">
      <Real start="0.0" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="C" valueReference="36" causality="parameter" variability="fixed" description="Outlet Windkessel: compliance C (0: the resistance R1 + R2)">
      <Real start="0.0" unit="m3/Pa" displayUnit="ml/mmHg"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="R2" valueReference="37" causality="parameter" variability="fixed" description="Outlet Windkessel: distal resistance R2 (0: the compliance held at p_out)">
      <Real start="0.0" unit="Pa.s/m3" displayUnit="mmHg.s/ml"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="p_out" valueReference="38" causality="parameter" variability="fixed" description="Outlet Windkessel: outflow (venous) pressure">
      <Real start="0.0" unit="Pa" displayUnit="mmHg"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="n_cells" valueReference="0" causality="parameter" variability="fixed" description="Number n of grid cells (n + 1 nodes)">
      <Integer start="800" min="4"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="wall_law" valueReference="1" causality="parameter" variability="fixed" description="0: the Zhou-Fung membrane of the paper (radial and axial wall motion); 1: the tube law P = P_dia + beta/A_d (sqrt(A) - sqrt(A_d)), beta = (4/3) sqrt(pi) E h, of the standard 1D model (parameters E, h, r_d, P_dia, zeta, alpha; docs/benchmark.md)">
      <Integer start="0" min="0"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="inlet" valueReference="2" causality="parameter" variability="fixed" description="0: the inlet pressure p_u (the paper&apos;s); 1: the prescribed inlet flow Q_in (p_u then gives only the initial pressure)">
      <Integer start="0" min="0"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="outlet" valueReference="3" causality="parameter" variability="fixed" description="0: the outlet flow Q_d (the paper&apos;s); 1: a three-element Windkessel R1 - C - R2 to p_out solved with the segment (Q_d unused)">
      <Integer start="0" min="0"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="solver_steps" valueReference="39" causality="local" variability="discrete" description="Accepted internal time steps">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="solver_rejected_steps" valueReference="40" causality="local" variability="discrete" description="Rejected internal steps (Newton failures and error-test failures), each retried shorter">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="solver_error_test_failures" valueReference="41" causality="local" variability="discrete" description="Internal steps rejected by the local error test (rtol &gt; 0)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="solver_newton_iterations" valueReference="42" causality="local" variability="discrete" description="Newton iterations of the time steps (residual evaluations)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="solver_jacobians" valueReference="43" causality="local" variability="discrete" description="Jacobian evaluations and factorisations">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="solver_smallest_step" valueReference="44" causality="local" variability="discrete" description="Smallest accepted internal step (0 before the first)">
      <Real unit="s" displayUnit="ms"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="solver_largest_step" valueReference="45" causality="local" variability="discrete" description="Largest accepted internal step (0 before the first)">
      <Real unit="s" displayUnit="ms"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
