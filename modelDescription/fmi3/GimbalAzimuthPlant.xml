<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="GimbalAzimuthPlant" instantiationToken="{18cc949e-3a8c-5252-b930-b73273b7acbc}" description="Azimuth drive of a two-axis gimbal: servo amplifier with bus saturation, brushless torque motor with back-EMF, optional drive/structure compliance, stick-slip friction, load inertia on a base that may rotate, encoder rate filter and a rate gyro on the load (physics-based model of Chapter 2 of &apos;Modeling of a Gimbal Azimuth Drive and Simulation of Control Techniques&apos;, UNM 2010)." author="gimbal-fmi project" version="0.1.0" generationTool="fmu-src 0.1.0" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="GimbalAzimuthPlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" providesEvaluateDiscreteStates="true" needsCompletedIntegratorStep="true"/>
  <CoSimulation modelIdentifier="GimbalAzimuthPlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false" canHandleVariableCommunicationStepSize="true" mightReturnEarlyFromDoStep="true"/>
  <UnitDefinitions>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="oz.in" factor="141.61193266123496"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
      <DisplayUnit name="deg/s2" factor="57.29577951308232"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
      <DisplayUnit name="mA" factor="1000.0"/>
    </Unit>
    <Unit name="N.m/A">
      <BaseUnit kg="1" m="2" s="-2" A="-1"/>
      <DisplayUnit name="oz.in/A" factor="141.61193266123496"/>
    </Unit>
    <Unit name="V.s/rad">
      <BaseUnit kg="1" m="2" s="-2" A="-1" rad="-1"/>
      <DisplayUnit name="V/krpm" factor="104.71975511965977"/>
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
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="N.m.s2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N.m.s">
      <BaseUnit kg="1" m="2" s="-1"/>
    </Unit>
    <Unit name="rad.s">
      <BaseUnit s="1" rad="1"/>
      <DisplayUnit name="deg.s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="A/s">
      <BaseUnit s="-1" A="1"/>
    </Unit>
    <Unit name="rad/s3">
      <BaseUnit s="-3" rad="1"/>
      <DisplayUnit name="deg/s3" factor="57.29577951308232"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: illegal calls, bad arguments, invalid parameters, refused states"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusFatal" description="Fatal errors: an internal fault; the instance is unusable"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" tolerance="1e-6" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="98" description="Simulation time (s)" causality="independent" variability="continuous"/>
    <Float64 name="u_cmd" valueReference="0" description="Analog command from the DSP to the servo amplifier (V)" causality="input" variability="continuous" unit="V" start="0.0"/>
    <Float64 name="tau_ext" valueReference="1" description="External or disturbance torque on the load, for coupling structural models (N.m)" causality="input" variability="continuous" unit="N.m" displayUnit="oz.in" start="0.0"/>
    <Float64 name="omega_base" valueReference="2" description="Inertial rate of the base the drive stands on, about the azimuth axis, for coupling a vehicle or a mount model; ramped over each step from the value set for the step before, so the base&apos;s acceleration is finite (rad/s)" causality="input" variability="continuous" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="theta" valueReference="3" description="Load angle about the azimuth axis (rad)" causality="output" variability="continuous" initial="calculated" unit="rad" displayUnit="deg"/>
    <Float64 name="theta_meas" valueReference="4" description="Encoder angle reading: the load angle after the extension.backlash play and the quantisation to counts (rad)" causality="output" variability="continuous" initial="calculated" unit="rad" displayUnit="deg"/>
    <Float64 name="omega" valueReference="5" description="True load rate relative to the base: what the encoder sees and what back-EMF and friction act on (rad/s)" causality="output" variability="continuous" initial="calculated" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="omega_meas" valueReference="6" description="Measured rate: encoder angle differentiated and smoothed by the 2nd-order low-pass (rad/s)" causality="output" variability="continuous" initial="calculated" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="omega_inertial" valueReference="7" description="Load rate in space: omega plus the base rate (rad/s)" causality="output" variability="continuous" initial="calculated" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="omega_gyro" valueReference="8" description="Rate gyro on the load: its rate in space through a 2nd-order response of gyro.bandwidth and gyro.damping (rad/s)" causality="output" variability="continuous" initial="calculated" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="tau_base" valueReference="9" description="Reaction torque of the drive on the base, motor stator and friction: the torque input of a base or mount model (N.m)" causality="output" variability="continuous" initial="calculated" unit="N.m" displayUnit="oz.in"/>
    <Float64 name="alpha" valueReference="10" description="Load angular acceleration relative to the base (rad/s2)" causality="output" variability="continuous" initial="calculated" unit="rad/s2" displayUnit="deg/s2"/>
    <Float64 name="current" valueReference="11" description="Winding current (A)" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="v_motor" valueReference="12" description="Voltage across the winding: after bus saturation, or what a current amplifier applies, R*i + Kb*N*omega (V)" causality="output" variability="continuous" initial="calculated" unit="V"/>
    <Float64 name="motor_torque" valueReference="13" description="Motor shaft torque Kt*i before the drive (N.m)" causality="output" variability="continuous" initial="calculated" unit="N.m" displayUnit="oz.in"/>
    <Float64 name="friction_torque" valueReference="14" description="Friction torque opposing the load; while stuck, the torque holding it (N.m)" causality="output" variability="continuous" initial="calculated" unit="N.m" displayUnit="oz.in"/>
    <Boolean name="saturated" valueReference="15" description="True while the amplifier output is at its limit: the bus voltage, or a current amplifier&apos;s current limit" causality="output" variability="discrete" initial="calculated"/>
    <Boolean name="stuck" valueReference="16" description="True while static friction holds the load at rest" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="amp.gain" valueReference="17" description="Servo amplifier gain: V/V for a voltage amplifier (28 V / 1.5 V), A/V for a current amplifier (amp.mode = 2) (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="18.666666666666668"/>
    <Float64 name="amp.bus_voltage" valueReference="18" description="Bus voltage: a voltage amplifier&apos;s output saturates at plus or minus this (V)" causality="parameter" variability="fixed" initial="exact" unit="V" min="0.0" start="28.0"/>
    <Float64 name="motor.kt" valueReference="19" description="Motor torque constant, 44.5 oz.in/A (N.m/A)" causality="parameter" variability="fixed" initial="exact" unit="N.m/A" displayUnit="oz.in/A" min="0.0" start="0.31424"/>
    <Float64 name="motor.kb" valueReference="20" description="Motor back-EMF constant; equals Kt in SI (V.s/rad)" causality="parameter" variability="fixed" initial="exact" unit="V.s/rad" displayUnit="V/krpm" min="0.0" start="0.31424"/>
    <Float64 name="motor.resistance" valueReference="21" description="Winding resistance (Ohm)" causality="parameter" variability="fixed" initial="exact" unit="Ohm" min="0.0" start="5.1"/>
    <Float64 name="motor.inductance" valueReference="22" description="Winding inductance; 0 is the thesis&apos;s static motor, 6.197 mH puts the electrical pole at 823 rad/s (H)" causality="parameter" variability="fixed" initial="exact" unit="H" displayUnit="mH" min="0.0" start="0.0"/>
    <Float64 name="drive.ratio" valueReference="23" description="Drive (Roto-Lok) ratio, motor turns per load turn (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="1.0"/>
    <Float64 name="load.inertia" valueReference="24" description="Load inertia about the azimuth axis, 5.7 lb.in.s2 (kg.m2)" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" displayUnit="lb.in.s2" min="0.0" start="0.644"/>
    <Float64 name="friction.static" valueReference="25" description="Static (breakaway) friction torque, 25 % of Kt*Imax (N.m)" causality="parameter" variability="fixed" initial="exact" unit="N.m" displayUnit="oz.in" min="0.0" start="0.4313098039215687"/>
    <Float64 name="friction.coulomb" valueReference="26" description="Coulomb (sliding) friction torque, 2/3 of static (N.m)" causality="parameter" variability="fixed" initial="exact" unit="N.m" displayUnit="oz.in" min="0.0" start="0.2875398692810458"/>
    <Float64 name="friction.viscous" valueReference="27" description="Viscous friction coefficient, numerically equal to static friction (N.m.s/rad)" causality="parameter" variability="fixed" initial="exact" unit="N.m.s/rad" min="0.0" start="0.4313098039215687"/>
    <Float64 name="current.bias" valueReference="28" description="Current-loop bias: offset current at standstill, entered as R*bias at a voltage amplifier&apos;s output, added to a current amplifier&apos;s (A)" causality="parameter" variability="fixed" initial="exact" unit="A" displayUnit="mA" start="0.0"/>
    <Boolean name="compliance.enabled" valueReference="29" description="Put the pseudo-dynamics compliance pair (thesis eq. 2.1) in the torque path" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="compliance.zero_freq" valueReference="30" description="Anti-resonance (zero pair) frequency of the compliance (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="8.0"/>
    <Float64 name="compliance.zero_damping" valueReference="31" description="Anti-resonance damping ratio (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.4"/>
    <Float64 name="compliance.pole_freq" valueReference="32" description="Resonance (pole pair) frequency of the compliance (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="60.0"/>
    <Float64 name="compliance.pole_damping" valueReference="33" description="Resonance damping ratio (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.25"/>
    <Int32 name="encoder.counts_per_rev" valueReference="34" description="Encoder counts per revolution; 0 is an ideal, unquantised encoder" causality="parameter" variability="fixed" initial="exact" min="0" max="2147483647" start="0"/>
    <Float64 name="encoder.filter_freq" valueReference="35" description="Cut-off of the 2nd-order low-pass on the differentiated encoder angle (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="60.0"/>
    <Float64 name="encoder.filter_damping" valueReference="36" description="Damping ratio of the encoder low-pass; 0.7071 is Butterworth (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.7071067811865476"/>
    <Float64 name="gyro.bandwidth" valueReference="37" description="Natural frequency of the rate gyro&apos;s 2nd-order response (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="100.0"/>
    <Float64 name="gyro.damping" valueReference="38" description="Damping ratio of the rate gyro&apos;s response; 0.7071 is Butterworth (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.7071067811865476"/>
    <Boolean name="extension.mode_enabled" valueReference="39" description="Apply a 2nd-order mode to the measured rate: a structural mode the encoder sees (found by gimbal diagnose)" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="extension.mode_freq" valueReference="40" description="Frequency of the measurement-side mode (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="90.0"/>
    <Float64 name="extension.mode_damping" valueReference="41" description="Damping ratio of the measurement-side mode (1)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.05"/>
    <Boolean name="extension.lag_enabled" valueReference="42" description="Apply a 1st-order lag to the measured rate (found by gimbal diagnose)" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="extension.lag_freq" valueReference="43" description="Corner frequency of the measurement-side lag (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="100.0"/>
    <Boolean name="extension.zero_enabled" valueReference="44" description="Apply a real zero to the measured rate, 1 + s/wz (a lead: a measurement-side filter or a tachometer mix), or 1 - s/wz with extension.zero_rhp (found by gimbal diagnose)" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="extension.zero_freq" valueReference="45" description="Frequency of the measurement-side zero (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="20.0"/>
    <Boolean name="extension.zero_rhp" valueReference="46" description="Put the measurement-side zero in the right half-plane, 1 - s/wz: a non-minimum-phase zero (a non-collocated sensor, a sampled-data artefact)" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Boolean name="extension.highpass_enabled" valueReference="47" description="High-pass the measured rate, s/(s + wh): an AC-coupled or washout-filtered rate sensor that loses the low frequencies (found by gimbal diagnose)" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="extension.highpass_freq" valueReference="48" description="Corner frequency of the measurement-side high-pass (Hz)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="1.0"/>
    <Float64 name="extension.delay" valueReference="49" description="Pure delay of the measured rate: sampling and computation latency; 0 for none (s)" causality="parameter" variability="fixed" initial="exact" unit="s" displayUnit="ms" min="0.0" max="1.0" start="0.0"/>
    <Float64 name="extension.backlash" valueReference="50" description="Full width of the play between load and encoder; the encoder lags the load at each reversal; 0 for none (rad)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" min="0.0" max="0.1" start="0.0"/>
    <Float64 name="motor.max_current" valueReference="51" description="Maximum current at full bus voltage and standstill, thesis eq. 2.4; a current amplifier&apos;s limit (A)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="A"/>
    <Float64 name="friction.breakaway_torque" valueReference="52" description="Torque that must be exceeded to leave standstill: max(static, Coulomb), the larger direction&apos;s with asymmetric friction (N.m)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="N.m" displayUnit="oz.in"/>
    <Float64 name="friction.breakaway_current" valueReference="53" description="Motor current that breaks the load away, breakaway torque / (ratio*Kt) (A)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="A"/>
    <Float64 name="load.max_acceleration" valueReference="54" description="Acceleration at full bus voltage from rest with friction ignored, thesis 2.7 rad/s2 (rad/s2)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="rad/s2" displayUnit="deg/s2"/>
    <Float64 name="load.max_rate" valueReference="55" description="Steady rate at full bus voltage, limited by back-EMF and friction, thesis Fig. 2.13 (rad/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="rad/s" displayUnit="deg/s"/>
    <Float64 name="motor.electrical_pole_freq" valueReference="56" description="Electrical pole R/(2 pi L) of the winding; 0 when the inductance is 0 (Hz)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Hz"/>
    <Float64 name="compliance.inertia_ratio" valueReference="57" description="Total over motor-side inertia implied by a two-mass reading of the compliance pair, (pole/zero)^2 (1)" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="solver.max_substep" valueReference="58" description="Longest internal sub-step of the exact-discretisation solver (s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="s"/>
    <Int32 name="amp.mode" valueReference="59" description="What the amplifier controls: 1 = voltage, 2 = current" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
    <Float64 name="amp.current_limit" valueReference="60" description="Current amplifier (amp.mode = 2): the winding current saturates at plus or minus this (A)" causality="parameter" variability="fixed" initial="exact" unit="A" min="0.0" start="5.490196078431373"/>
    <Int32 name="friction.asymmetric" valueReference="61" description="Friction that differs with the direction of motion: 0 = the same both ways, 1 = friction.coulomb_neg and friction.viscous_neg act in the negative direction (static friction stays one value)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Float64 name="friction.coulomb_neg" valueReference="62" description="Coulomb friction in the negative direction, with friction.asymmetric = 1 (N.m)" causality="parameter" variability="fixed" initial="exact" unit="N.m" displayUnit="oz.in" min="0.0" start="0.2875398692810458"/>
    <Float64 name="friction.viscous_neg" valueReference="63" description="Viscous friction in the negative direction, with friction.asymmetric = 1 (N.m.s/rad)" causality="parameter" variability="fixed" initial="exact" unit="N.m.s/rad" min="0.0" start="0.4313098039215687"/>
    <Float64 name="init.theta" valueReference="64" description="Load angle at the start, the initial condition of a run that starts moving, such as one segment of a measured record (rad)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="init.omega" valueReference="65" description="Load rate relative to the base at the start, sliding that way with the encoder filter and the gyro settled on it; 0 starts the drive at rest (rad/s)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" displayUnit="deg/s" start="0.0"/>
    <Float64 name="state.current" valueReference="66" description="Winding current; follows the amplifier at once without inductance (A)" causality="local" variability="continuous" initial="calculated" unit="A" nominal="1.0"/>
    <Float64 name="state.omega" valueReference="67" description="Load rate relative to the base (rad/s)" causality="local" variability="continuous" initial="calculated" unit="rad/s" nominal="0.1"/>
    <Float64 name="state.theta" valueReference="68" description="Load angle relative to the base (rad)" causality="local" variability="continuous" initial="calculated" unit="rad" nominal="1.0"/>
    <Float64 name="state.compliance[1]" valueReference="69" description="First state of the compliance pair filtering the motor torque, T/b0 at rest; zero when compliance is off (N.m.s2)" causality="local" variability="continuous" initial="calculated" unit="N.m.s2" nominal="1e-5"/>
    <Float64 name="state.compliance[2]" valueReference="70" description="Second state of the compliance pair, the first&apos;s rate (N.m.s)" causality="local" variability="continuous" initial="calculated" unit="N.m.s" nominal="0.001"/>
    <Float64 name="state.encoder_filter.angle" valueReference="71" description="Encoder angle through the rate filter&apos;s 2nd-order low-pass (rad)" causality="local" variability="continuous" initial="calculated" unit="rad" nominal="1.0"/>
    <Float64 name="state.encoder_filter.rate" valueReference="72" description="Its rate: the filtered encoder rate before the extension (rad/s)" causality="local" variability="continuous" initial="calculated" unit="rad/s" nominal="0.1"/>
    <Float64 name="state.extension.mode[1]" valueReference="73" description="First state of the extension&apos;s measurement-side mode; zero when it is off (rad.s)" causality="local" variability="continuous" initial="calculated" unit="rad.s" nominal="1e-5"/>
    <Float64 name="state.extension.mode[2]" valueReference="74" description="Second state of the extension&apos;s mode, the first&apos;s rate (rad)" causality="local" variability="continuous" initial="calculated" unit="rad" nominal="0.001"/>
    <Float64 name="state.extension.lag" valueReference="75" description="State of the extension&apos;s first-order lag; zero when it is off (rad/s)" causality="local" variability="continuous" initial="calculated" unit="rad/s" nominal="0.1"/>
    <Float64 name="state.extension.highpass" valueReference="76" description="State of the extension&apos;s high-pass: its low-passed input; zero when it is off (rad/s)" causality="local" variability="continuous" initial="calculated" unit="rad/s" nominal="0.1"/>
    <Float64 name="state.gyro.rate" valueReference="77" description="Rate gyro&apos;s output state: the load&apos;s rate in space through its 2nd-order response (rad/s)" causality="local" variability="continuous" initial="calculated" unit="rad/s" nominal="0.1"/>
    <Float64 name="state.gyro.acceleration" valueReference="78" description="Rate gyro&apos;s second state, its output&apos;s rate (rad/s2)" causality="local" variability="continuous" initial="calculated" unit="rad/s2" nominal="1.0"/>
    <Float64 name="der(state.current)" valueReference="79" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="A/s" derivative="66"/>
    <Float64 name="der(state.omega)" valueReference="80" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="67"/>
    <Float64 name="der(state.theta)" valueReference="81" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="68"/>
    <Float64 name="der(state.compliance[1])" valueReference="82" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="N.m.s" derivative="69"/>
    <Float64 name="der(state.compliance[2])" valueReference="83" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="N.m" derivative="70"/>
    <Float64 name="der(state.encoder_filter.angle)" valueReference="84" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="71"/>
    <Float64 name="der(state.encoder_filter.rate)" valueReference="85" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="72"/>
    <Float64 name="der(state.extension.mode[1])" valueReference="86" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad" derivative="73"/>
    <Float64 name="der(state.extension.mode[2])" valueReference="87" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="74"/>
    <Float64 name="der(state.extension.lag)" valueReference="88" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="75"/>
    <Float64 name="der(state.extension.highpass)" valueReference="89" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="76"/>
    <Float64 name="der(state.gyro.rate)" valueReference="90" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="77"/>
    <Float64 name="der(state.gyro.acceleration)" valueReference="91" description="Time derivative of the state of the same name, in the present modes (friction, amplifier region, play contact)" causality="local" variability="continuous" initial="calculated" unit="rad/s3" derivative="78"/>
    <Float64 name="indicator.friction[1]" valueReference="92" description="Stick-slip event indicator 1: while stuck, the margin of the applied torque to breakaway forward; while sliding, the rate in the sliding direction plus a 1e-9 rad/s hysteresis, zero at re-stick (N.m while stuck, rad/s while sliding)" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="indicator.friction[2]" valueReference="93" description="Stick-slip event indicator 2: while stuck, the margin to breakaway backward (N.m); while sliding, 1 (1)" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="indicator.amplifier[1]" valueReference="94" description="Amplifier event indicator 1: while linear, the margin of the demand to the upper limit; at a limit, how far the demand is past it plus a 1e-9 hysteresis, zero where it leaves (V, or A for a current amplifier)" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="indicator.amplifier[2]" valueReference="95" description="Amplifier event indicator 2: while linear, the margin of the demand to the lower limit (V, or A); at a limit, 1 (1)" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="indicator.play[1]" valueReference="96" description="Backlash event indicator 1: while free in the play, the margin to taking it up forward plus a 1e-9 rad hysteresis (rad); while pushing, the load&apos;s rate in the pushing direction plus 1e-9 rad/s, zero where the load turns back (rad/s); without play, 1 (1)" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="indicator.play[2]" valueReference="97" description="Backlash event indicator 2: while free, the margin to taking up the play backward plus 1e-9 rad (rad); while pushing or without play, 1 (1)" causality="local" variability="continuous" initial="calculated"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies="66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="4" dependencies="66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="5" dependencies="66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="6" dependencies="66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="7" dependencies="66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="8" dependencies="66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="9" dependencies="0 1 66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="10" dependencies="0 1 66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="11" dependencies="0 66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="12" dependencies="0 66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="13" dependencies="0 66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="14" dependencies="0 1 66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="15" dependencies="0 66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <Output valueReference="16" dependencies="66 67 68 69 70 71 72 73 74 75 76 77 78"/>
    <ContinuousStateDerivative valueReference="79"/>
    <ContinuousStateDerivative valueReference="80"/>
    <ContinuousStateDerivative valueReference="81"/>
    <ContinuousStateDerivative valueReference="82"/>
    <ContinuousStateDerivative valueReference="83"/>
    <ContinuousStateDerivative valueReference="84"/>
    <ContinuousStateDerivative valueReference="85"/>
    <ContinuousStateDerivative valueReference="86"/>
    <ContinuousStateDerivative valueReference="87"/>
    <ContinuousStateDerivative valueReference="88"/>
    <ContinuousStateDerivative valueReference="89"/>
    <ContinuousStateDerivative valueReference="90"/>
    <ContinuousStateDerivative valueReference="91"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="16"/>
    <InitialUnknown valueReference="51"/>
    <InitialUnknown valueReference="52"/>
    <InitialUnknown valueReference="53"/>
    <InitialUnknown valueReference="54"/>
    <InitialUnknown valueReference="55"/>
    <InitialUnknown valueReference="56"/>
    <InitialUnknown valueReference="57"/>
    <InitialUnknown valueReference="58"/>
    <InitialUnknown valueReference="66"/>
    <InitialUnknown valueReference="67"/>
    <InitialUnknown valueReference="68"/>
    <InitialUnknown valueReference="69"/>
    <InitialUnknown valueReference="70"/>
    <InitialUnknown valueReference="71"/>
    <InitialUnknown valueReference="72"/>
    <InitialUnknown valueReference="73"/>
    <InitialUnknown valueReference="74"/>
    <InitialUnknown valueReference="75"/>
    <InitialUnknown valueReference="76"/>
    <InitialUnknown valueReference="77"/>
    <InitialUnknown valueReference="78"/>
    <InitialUnknown valueReference="79"/>
    <InitialUnknown valueReference="80"/>
    <InitialUnknown valueReference="81"/>
    <InitialUnknown valueReference="82"/>
    <InitialUnknown valueReference="83"/>
    <InitialUnknown valueReference="84"/>
    <InitialUnknown valueReference="85"/>
    <InitialUnknown valueReference="86"/>
    <InitialUnknown valueReference="87"/>
    <InitialUnknown valueReference="88"/>
    <InitialUnknown valueReference="89"/>
    <InitialUnknown valueReference="90"/>
    <InitialUnknown valueReference="91"/>
    <EventIndicator valueReference="92"/>
    <EventIndicator valueReference="93"/>
    <EventIndicator valueReference="94"/>
    <EventIndicator valueReference="95"/>
    <EventIndicator valueReference="96"/>
    <EventIndicator valueReference="97"/>
  </ModelStructure>
</fmiModelDescription>
