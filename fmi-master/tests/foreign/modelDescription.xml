<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Accumulator" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
  description="A hand-written C test FMU: y' = k u, or y = k u" generationTool="hand-written C"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Accumulator" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <TypeDefinitions>
    <SimpleType name="Mode">
      <Enumeration>
        <Item name="integrate" value="1"/>
        <Item name="follow" value="2"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed" description="gain">
      <Real start="2"/>
    </ScalarVariable>
    <ScalarVariable name="steps" valueReference="3" causality="output" variability="discrete" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="positive" valueReference="4" causality="output" variability="discrete" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="mode" valueReference="5" causality="parameter" variability="fixed">
      <Enumeration declaredType="Mode" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="label" valueReference="6" causality="input" variability="discrete" description="any text">
      <String start=""/>
    </ScalarVariable>
    <ScalarVariable name="echo" valueReference="7" causality="output" variability="discrete" initial="exact" description="the label">
      <String start=""/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="8"/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
