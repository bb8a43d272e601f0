<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="GimbalRateController" instantiationToken="{50550b38-da91-5b10-a6b1-d7a5f5b0e99f}" description="Sampled rate-loop controller of the gimbal azimuth axis: the thesis&apos;s classical filterset (PI, lead, low-pass) or observer-based state feedback by pole placement or LQR, with output saturation and anti-windup." author="gimbal-fmi project" version="0.1.0" generationTool="fmu-src 0.1.0" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="GimbalRateController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" providesEvaluateDiscreteStates="true" needsCompletedIntegratorStep="true"/>
  <CoSimulation modelIdentifier="GimbalRateController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false" canHandleVariableCommunicationStepSize="true" mightReturnEarlyFromDoStep="false"/>
  <UnitDefinitions>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="V.s/rad">
      <BaseUnit kg="1" m="2" s="-2" A="-1" rad="-1"/>
      <DisplayUnit name="V/krpm" factor="104.71975511965977"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="N.m/A">
      <BaseUnit kg="1" m="2" s="-2" A="-1"/>
      <DisplayUnit name="oz.in/A" factor="141.61193266123496"/>
    </Unit>
    <Unit name="Ohm">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="H">
      <BaseUnit kg="1" m="2" s="-2" A="-2"/>
      <DisplayUnit name="mH" factor="1000.0"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
      <DisplayUnit name="lb.in.s2" factor="8.850745791327185"/>
      <DisplayUnit name="lb.in2" factor="3417.171898209399"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
      <DisplayUnit name="oz.in.s/rad" factor="141.61193266123496"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: illegal calls, bad arguments, invalid parameters, refused states"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusFatal" description="Fatal errors: an internal fault; the instance is unusable"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="2.0" tolerance="1e-6" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="78" description="Simulation time (s)" causality="independent" variability="continuous"/>
    <Float64 name="rate_cmd" valueReference="0" description="Commanded azimuth rate (rad/s)" causality="input" variability="continuous" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="omega_meas" valueReference="1" description="Measured rate from the encoder (rad/s)" causality="input" variability="continuous" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="omega_gyro" valueReference="2" description="Measured rate from the rate gyro on the load, fed back when feedback = 2 (rad/s)" causality="input" variability="continuous" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="theta" valueReference="3" description="Measured azimuth angle; wired as in the thesis, not used by the rate laws (rad)" causality="input" variability="continuous" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="u_cmd" valueReference="4" description="Analog command to the servo amplifier, held between samples (V)" causality="output" variability="continuous" initial="calculated" unit="V"/>
    <Boolean name="saturated" valueReference="5" description="True while the last sample hit the output limit" causality="output" variability="discrete" initial="calculated"/>
    <Int32 name="law" valueReference="6" description="Control law: 1 = classical, 2 = pole_placement, 3 = lqr" causality="parameter" variability="fixed" initial="exact" min="1" max="3" start="1"/>
    <Int32 name="feedback" valueReference="7" description="Measured rate the law feeds back: 1 = encoder, 2 = gyro" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
    <Float64 name="sample_time" valueReference="8" description="DSP sample period (s)" causality="parameter" variability="fixed" initial="exact" unit="s" displayUnit="ms" min="0.0" start="0.001"/>
    <Float64 name="output.limit" valueReference="9" description="Saturation of u_cmd: the DSP&apos;s full-scale analog output (V)" causality="parameter" variability="fixed" initial="exact" unit="V" min="0.0" start="1.5"/>
    <Float64 name="classical.rate_to_volts" valueReference="10" description="Rate-to-volts scaling, 1.5 V per 2.5 rad/s (V.s/rad)" causality="parameter" variability="fixed" initial="exact" unit="V.s/rad" min="0.0" start="0.6"/>
    <Int32 name="classical.filterset" valueReference="11" description="Filterset of the classical law: 1 = gimbal, 2 = model, 3 = custom" causality="parameter" variability="fixed" initial="exact" min="1" max="3" start="1"/>
    <Float64 name="classical.loop_gain" valueReference="12" description="Rate-loop gain K of the custom set (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="5.0"/>
    <Float64 name="classical.pi_freq" valueReference="13" description="PI corner (integral over proportional gain) of the custom set (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="0.9"/>
    <Float64 name="classical.lead_zero_freq" valueReference="14" description="Lead zero of the custom set (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="4.1"/>
    <Float64 name="classical.lead_gain_db" valueReference="15" description="High-frequency gain of the lead of the custom set (dB)" causality="parameter" variability="fixed" initial="exact" start="6.0"/>
    <Float64 name="classical.lowpass1_freq" valueReference="16" description="First low-pass cut-off of the custom set (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="3.4"/>
    <Int32 name="classical.lowpass1_order" valueReference="17" description="First low-pass order of the custom set: 0 none, 1, 2" causality="parameter" variability="fixed" initial="exact" min="0" max="2" start="1"/>
    <Float64 name="classical.lowpass2_freq" valueReference="18" description="Second low-pass cut-off of the custom set (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="12.0"/>
    <Int32 name="classical.lowpass2_order" valueReference="19" description="Second low-pass order of the custom set: 0 none, 1, 2" causality="parameter" variability="fixed" initial="exact" min="0" max="2" start="0"/>
    <Float64 name="classical.lowpass_damping" valueReference="20" description="Damping ratio of 2nd-order low-passes of the custom set (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.7071067811865476"/>
    <Int32 name="design.model" valueReference="21" description="Design model of the state-feedback laws: 1 = plant, 2 = thesis_linear" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
    <Float64 name="design.plant.amp.gain" valueReference="22" description="In the plant design model: Servo amplifier gain: V/V for a voltage amplifier (28 V / 1.5 V), A/V for a current amplifier (amp.mode = 2) (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="18.666666666666668"/>
    <Float64 name="design.plant.motor.kt" valueReference="23" description="In the plant design model: Motor torque constant, 44.5 oz.in/A (N.m/A)" causality="parameter" variability="fixed" initial="exact" unit="N.m/A" displayUnit="oz.in/A" min="0.0" start="0.31424"/>
    <Float64 name="design.plant.motor.kb" valueReference="24" description="In the plant design model: Motor back-EMF constant; equals Kt in SI (V.s/rad)" causality="parameter" variability="fixed" initial="exact" unit="V.s/rad" displayUnit="V/krpm" min="0.0" start="0.31424"/>
    <Float64 name="design.plant.motor.resistance" valueReference="25" description="In the plant design model: Winding resistance (Ohm)" causality="parameter" variability="fixed" initial="exact" unit="Ohm" min="0.0" start="5.1"/>
    <Float64 name="design.plant.motor.inductance" valueReference="26" description="In the plant design model: Winding inductance; 0 is the thesis&apos;s static motor, 6.197 mH puts the electrical pole at 823 rad/s (H)" causality="parameter" variability="fixed" initial="exact" unit="H" displayUnit="mH" min="0.0" start="0.0"/>
    <Float64 name="design.plant.drive.ratio" valueReference="27" description="In the plant design model: Drive (Roto-Lok) ratio, motor turns per load turn (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="1.0"/>
    <Float64 name="design.plant.load.inertia" valueReference="28" description="In the plant design model: Load inertia about the azimuth axis, 5.7 lb.in.s2 (kg.m2)" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" displayUnit="lb.in.s2" min="0.0" start="0.644"/>
    <Float64 name="design.plant.friction.viscous" valueReference="29" description="In the plant design model: Viscous friction coefficient, numerically equal to static friction (N.m.s/rad)" causality="parameter" variability="fixed" initial="exact" unit="N.m.s/rad" min="0.0" start="0.4313098039215687"/>
    <Boolean name="design.plant.compliance.enabled" valueReference="30" description="In the plant design model: Put the pseudo-dynamics compliance pair (thesis eq. 2.1) in the torque path" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="design.plant.compliance.zero_freq" valueReference="31" description="In the plant design model: Anti-resonance (zero pair) frequency of the compliance (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="8.0"/>
    <Float64 name="design.plant.compliance.zero_damping" valueReference="32" description="In the plant design model: Anti-resonance damping ratio (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.4"/>
    <Float64 name="design.plant.compliance.pole_freq" valueReference="33" description="In the plant design model: Resonance (pole pair) frequency of the compliance (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="60.0"/>
    <Float64 name="design.plant.compliance.pole_damping" valueReference="34" description="In the plant design model: Resonance damping ratio (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.25"/>
    <Float64 name="design.plant.encoder.filter_freq" valueReference="35" description="In the plant design model: Cut-off of the 2nd-order low-pass on the differentiated encoder angle (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="60.0"/>
    <Float64 name="design.plant.encoder.filter_damping" valueReference="36" description="In the plant design model: Damping ratio of the encoder low-pass; 0.7071 is Butterworth (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.7071067811865476"/>
    <Float64 name="design.plant.gyro.bandwidth" valueReference="37" description="In the plant design model: Natural frequency of the rate gyro&apos;s 2nd-order response (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="100.0"/>
    <Float64 name="design.plant.gyro.damping" valueReference="38" description="In the plant design model: Damping ratio of the rate gyro&apos;s response; 0.7071 is Butterworth (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.7071067811865476"/>
    <Float64 name="pole_placement.pole1_freq" valueReference="39" description="First closed-loop pole, negative real; used when the design model has at least 1 states (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-10.0"/>
    <Float64 name="pole_placement.pole2_freq" valueReference="40" description="Second closed-loop pole, negative real; used when the design model has at least 2 states (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-15.0"/>
    <Float64 name="pole_placement.pole3_freq" valueReference="41" description="Third closed-loop pole, negative real; used when the design model has at least 3 states (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-20.0"/>
    <Float64 name="pole_placement.pole4_freq" valueReference="42" description="Fourth closed-loop pole, negative real; used when the design model has at least 4 states (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-25.0"/>
    <Float64 name="pole_placement.pole5_freq" valueReference="43" description="Fifth closed-loop pole, negative real; used when the design model has at least 5 states (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-30.0"/>
    <Float64 name="pole_placement.pole6_freq" valueReference="44" description="Sixth closed-loop pole, negative real; used when the design model has at least 6 states (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-35.0"/>
    <Float64 name="observer.pole1_freq" valueReference="45" description="First observer pole of the design states, negative real (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-500.0"/>
    <Float64 name="observer.pole2_freq" valueReference="46" description="Second observer pole of the design states, negative real (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-520.0"/>
    <Float64 name="observer.pole3_freq" valueReference="47" description="Third observer pole of the design states, negative real (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-530.0"/>
    <Float64 name="observer.pole4_freq" valueReference="48" description="Fourth observer pole of the design states, negative real (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-540.0"/>
    <Float64 name="observer.pole5_freq" valueReference="49" description="Fifth observer pole of the design states, negative real (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-550.0"/>
    <Float64 name="observer.pole6_freq" valueReference="50" description="Sixth observer pole of the design states, negative real (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-560.0"/>
    <Float64 name="observer.disturbance_pole_freq" valueReference="51" description="Observer pole of the disturbance estimate, negative real (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" start="-20.0"/>
    <Boolean name="observer.estimate_disturbance" valueReference="52" description="Estimate and cancel a constant input disturbance (friction, bias): integral action the thesis&apos;s designs lack" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Float64 name="lqr.q1" valueReference="53" description="LQR state weight on the first design state (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="1.0"/>
    <Float64 name="lqr.q2" valueReference="54" description="LQR state weight on the second design state (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.1"/>
    <Float64 name="lqr.q3" valueReference="55" description="LQR state weight on the third design state (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.1"/>
    <Float64 name="lqr.q4" valueReference="56" description="LQR state weight on the fourth design state (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.1"/>
    <Float64 name="lqr.q5" valueReference="57" description="LQR state weight on the fifth design state (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.1"/>
    <Float64 name="lqr.q6" valueReference="58" description="LQR state weight on the sixth design state (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.1"/>
    <Float64 name="lqr.r" valueReference="59" description="LQR input weight; 0 means the Frobenius norm of Q, the thesis&apos;s choice (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.0"/>
    <Int32 name="design.order" valueReference="60" description="Number of states of the design model, computed at initialisation" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.k1" valueReference="61" description="State-feedback gain on the first design state, computed at initialisation (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.k2" valueReference="62" description="State-feedback gain on the second design state, computed at initialisation (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.k3" valueReference="63" description="State-feedback gain on the third design state, computed at initialisation (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.k4" valueReference="64" description="State-feedback gain on the fourth design state, computed at initialisation (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.k5" valueReference="65" description="State-feedback gain on the fifth design state, computed at initialisation (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.k6" valueReference="66" description="State-feedback gain on the sixth design state, computed at initialisation (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.l1" valueReference="67" description="Discrete observer gain entry 1: the design states, then the disturbance estimate (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.l2" valueReference="68" description="Discrete observer gain entry 2: the design states, then the disturbance estimate (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.l3" valueReference="69" description="Discrete observer gain entry 3: the design states, then the disturbance estimate (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.l4" valueReference="70" description="Discrete observer gain entry 4: the design states, then the disturbance estimate (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.l5" valueReference="71" description="Discrete observer gain entry 5: the design states, then the disturbance estimate (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.l6" valueReference="72" description="Discrete observer gain entry 6: the design states, then the disturbance estimate (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.l7" valueReference="73" description="Discrete observer gain entry 7: the design states, then the disturbance estimate (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="gain.n" valueReference="74" description="Reference scaling H_k(0)^-1 of the state-feedback laws (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Int32 name="design.plant.amp.mode" valueReference="75" description="In the plant design model: What the amplifier controls: 1 = voltage, 2 = current" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
    <Int32 name="design.plant.friction.asymmetric" valueReference="76" description="In the plant design model: Friction that differs with the direction of motion: 0 = the same both ways, 1 = friction.coulomb_neg and friction.viscous_neg act in the negative direction (static friction stays one value)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Float64 name="design.plant.friction.viscous_neg" valueReference="77" description="In the plant design model: Viscous friction in the negative direction, with friction.asymmetric = 1 (N.m.s/rad)" causality="parameter" variability="fixed" initial="exact" unit="N.m.s/rad" min="0.0" start="0.4313098039215687"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="60"/>
    <InitialUnknown valueReference="61"/>
    <InitialUnknown valueReference="62"/>
    <InitialUnknown valueReference="63"/>
    <InitialUnknown valueReference="64"/>
    <InitialUnknown valueReference="65"/>
    <InitialUnknown valueReference="66"/>
    <InitialUnknown valueReference="67"/>
    <InitialUnknown valueReference="68"/>
    <InitialUnknown valueReference="69"/>
    <InitialUnknown valueReference="70"/>
    <InitialUnknown valueReference="71"/>
    <InitialUnknown valueReference="72"/>
    <InitialUnknown valueReference="73"/>
    <InitialUnknown valueReference="74"/>
  </ModelStructure>
</fmiModelDescription>
