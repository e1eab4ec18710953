<ProbeCalibrationResult version="2.0">
  <CalibrationResults>
    <Transform From="Image" To="Probe"
      Matrix="
        -0.000519165	0.0744587	0.000837223	11.2137
        -0.0803067	-6.68987e-005	0.00174527	48.4162
        0.00181709	-0.000804192	0.0773718	-0.398993
        0	0	0	1"
      />
  </CalibrationResults>
  <ErrorReport>
    <ReprojectionError3DStatistics ValidationMeanMm="0.539932" ValidationStdDevMm="0.223536" CalibrationMeanMm="0.479116" CalibrationStdDevMm="0.22656"/>
    <ReprojectionError2DStatistics>
      <Wire Name="7:G1_g1" ValidationMeanPx="3.76608 0.507533" ValidationStdDevPx="4.60637 1.94084" CalibrationMeanPx="4.06465 0.914865" CalibrationStdDevPx="4.15228 2.37901"/>
      <Wire Name="8:L1_h1" ValidationMeanPx="-2.24858 -0.483574" ValidationStdDevPx="4.35077 1.80755" CalibrationMeanPx="-0.766792 -0.102771" CalibrationStdDevPx="4.38337 1.97441"/>
      <Wire Name="9:M1_m1" ValidationMeanPx="-3.8441 2.31486" ValidationStdDevPx="4.22766 2.46426" CalibrationMeanPx="-4.99292 2.61808" CalibrationStdDevPx="4.31832 2.18796"/>
      <Wire Name="4:G3_g3" ValidationMeanPx="5.61379 -4.50138" ValidationStdDevPx="4.62272 1.62898" CalibrationMeanPx="5.66644 -4.04393" CalibrationStdDevPx="4.4239 2.07239"/>
      <Wire Name="5:H3_l3" ValidationMeanPx="1.39303 0.350067" ValidationStdDevPx="3.74148 1.798" CalibrationMeanPx="1.08878 -0.214254" CalibrationStdDevPx="3.27812 2.19571"/>
      <Wire Name="6:M3_m3" ValidationMeanPx="-1.42348 4.19575" ValidationStdDevPx="4.96621 2.01555" CalibrationMeanPx="-3.31016 3.89845" CalibrationStdDevPx="4.02166 2.12192"/>
      <Wire Name="1:H5_h5" ValidationMeanPx="1.05653 -0.302302" ValidationStdDevPx="4.0291 1.83943" CalibrationMeanPx="2.22232 0.141502" CalibrationStdDevPx="4.53145 2.12241"/>
      <Wire Name="2:L5_i5" ValidationMeanPx="-2.48513 -0.65625" ValidationStdDevPx="4.22578 1.88789" CalibrationMeanPx="-0.922811 -0.188804" CalibrationStdDevPx="5.15121 2.02239"/>
      <Wire Name="3:M5_m5" ValidationMeanPx="-2.28536 -1.34263" ValidationStdDevPx="5.02972 2.00435" CalibrationMeanPx="-3.45283 -1.03977" CalibrationStdDevPx="4.90565 2.45244"/>
    </ReprojectionError2DStatistics>
    <ValidationData>
      <Frame Index="0" SegmentationStatus="OK">
        <SegmentedPoints>
          <Point WireName="7:G1_g1" Position="605.737 191.888 0"/>
          <Point WireName="8:L1_h1" Position="436.207 181.136 0"/>
          <Point WireName="9:M1_m1" Position="222.634 173.315 0"/>
          <Point WireName="4:G3_g3" Position="600.78 319.851 0"/>
          <Point WireName="5:H3_l3" Position="384.833 313.636 0"/>
          <Point WireName="6:M3_m3" Position="218.503 308.323 0"/>
          <Point WireName="1:H5_h5" Position="528.147 454.903 0"/>
          <Point WireName="2:L5_i5" Position="385.572 448.287 0"/>
          <Point WireName="3:M5_m5" Position="210.498 438.047 0"/>
        </SegmentedPoints>
        <ReprojectionError3DList>
          <ReprojectionError3D WireName="8:L1_h1" ErrorMm="0.380907"/>
          <ReprojectionError3D WireName="5:H3_l3" ErrorMm="0.237173"/>
          <ReprojectionError3D WireName="2:L5_i5" ErrorMm="0.148754"/>
        </ReprojectionError3DList>
        <ReprojectionError2DList>
          <ReprojectionError2D WireName="7:G1_g1" ErrorPx="3.95676 -1.03224"/>
          <ReprojectionError2D WireName="8:L1_h1" ErrorPx="-2.68373 -1.38974"/>
          <ReprojectionError2D WireName="9:M1_m1" ErrorPx="-6.20488 4.19208"/>
          <ReprojectionError2D WireName="4:G3_g3" ErrorPx="5.6323 -7.14354"/>
          <ReprojectionError2D WireName="5:H3_l3" ErrorPx="-1.11246 -0.00925193"/>
          <ReprojectionError2D WireName="6:M3_m3" ErrorPx="-3.70332 5.12498"/>
          <ReprojectionError2D WireName="1:H5_h5" ErrorPx="1.78888 -2.20046"/>
          <ReprojectionError2D WireName="2:L5_i5" ErrorPx="-1.81767 0.050952"/>
          <ReprojectionError2D WireName="3:M5_m5" ErrorPx="-5.07516 0.774938"/>
        </ReprojectionError2DList>
        <TrackedFrame Timestamp="2588.14" ImageDataValid="true" NumberOfBits="8" FrameSize="820 616">
          <CustomFrameField Name="ProbeToTrackerTransform" Value="0.239045 -0.899263 0.366311 287.271 -0.276161 0.298706 0.913515 -28.7887 -0.930909 -0.319532 -0.176937 -14.817 0 0 0 1"/>
          <CustomFrameField Name="ProbeToTrackerTransformStatus" Value="OK"/>
          <CustomFrameField Name="ReferenceToTrackerTransform" Value="0.203242 0.91283 -0.354167 338.515 -0.274155 -0.294194 -0.915581 -68.4428 -0.939964 0.283181 0.190464 -24.56 0 0 0 1"/>
          <CustomFrameField Name="ReferenceToTrackerTransformStatus" Value="OK"/>
          <CustomFrameField Name="StylusToTrackerTransform" Value="-0.987688 -0.111084 -0.110151 151.489 -0.0566945 -0.40208 0.913847 219.071 -0.145803 0.908841 0.390832 -134.982 0 0 0 1"/>
          <CustomFrameField Name="StylusToTrackerTransformStatus" Value="OK"/>
          <CustomFrameField Name="Timestamp" Value="2588.141729"/>
          <Segmentation SegmentationStatus="OK">
            <SegmentedPoints>
              <Point ID="0" Position="605.737 191.888 0"/>
              <Point ID="1" Position="436.207 181.136 0"/>
              <Point ID="2" Position="222.634 173.315 0"/>
              <Point ID="3" Position="600.78 319.851 0"/>
              <Point ID="4" Position="384.833 313.636 0"/>
              <Point ID="5" Position="218.503 308.323 0"/>
              <Point ID="6" Position="528.147 454.903 0"/>
              <Point ID="7" Position="385.572 448.287 0"/>
              <Point ID="8" Position="210.498 438.047 0"/>
            </SegmentedPoints>
          </Segmentation>
        </TrackedFrame>
      </Frame>
    </ValidationData>
    <CalibrationData>
      <Frame Index="0" SegmentationStatus="OK">
        <SegmentedPoints>
          <Point WireName="7:G1_g1" Position="592.1 195.808 0"/>
          <Point WireName="8:L1_h1" Position="498.569 187.81 0"/>
          <Point WireName="9:M1_m1" Position="208.028 175.915 0"/>
          <Point WireName="4:G3_g3" Position="584.254 324.58 0"/>
          <Point WireName="5:H3_l3" Position="288.568 312.016 0"/>
          <Point WireName="6:M3_m3" Position="203.753 308.829 0"/>
          <Point WireName="1:H5_h5" Position="514.388 461.689 0"/>
          <Point WireName="2:L5_i5" Position="438.79 456.423 0"/>
          <Point WireName="3:M5_m5" Position="194.347 441.71 0"/>
        </SegmentedPoints>
        <MiddleWires>
          <MiddleWire PositionInImageFrame="498.569 187.81 0 1" PositionInProbeFrame="24.8858 7.84206 0.7266 1"/>
          <MiddleWire PositionInImageFrame="288.568 312.016 0 1" PositionInProbeFrame="34.0736 24.3626 0.793687 1"/>
          <MiddleWire PositionInImageFrame="438.79 456.423 0 1" PositionInProbeFrame="44.7682 12.5356 0.0463263 1"/>
        </MiddleWires>
        <ReprojectionError3DList>
          <ReprojectionError3D WireName="8:L1_h1" ErrorMm="0.643378"/>
          <ReprojectionError3D WireName="5:H3_l3" ErrorMm="1.27758"/>
          <ReprojectionError3D WireName="2:L5_i5" ErrorMm="0.6451"/>
        </ReprojectionError3DList>
        <ReprojectionError2DList>
          <ReprojectionError2D WireName="7:G1_g1" ErrorPx="-4.00874 2.82419"/>
          <ReprojectionError2D WireName="8:L1_h1" ErrorPx="-8.49452 0.212156"/>
          <ReprojectionError2D WireName="9:M1_m1" ErrorPx="-14.3584 5.53301"/>
          <ReprojectionError2D WireName="4:G3_g3" ErrorPx="-4.9526 -2.89965"/>
          <ReprojectionError2D WireName="5:H3_l3" ErrorPx="-4.40864 2.45144"/>
          <ReprojectionError2D WireName="6:M3_m3" ErrorPx="-11.7312 3.95136"/>
          <ReprojectionError2D WireName="1:H5_h5" ErrorPx="-5.63016 3.48"/>
          <ReprojectionError2D WireName="2:L5_i5" ErrorPx="-7.62354 2.66579"/>
          <ReprojectionError2D WireName="3:M5_m5" ErrorPx="-14.2356 2.3359"/>
        </ReprojectionError2DList>
        <TrackedFrame Timestamp="2572.91" ImageDataValid="true" NumberOfBits="8" FrameSize="820 616">
          <CustomFrameField Name="ProbeToTrackerTransform" Value="0.214041 -0.922145 0.322235 284.342 -0.358213 0.232802 0.90415 -37.5047 -0.908774 -0.308954 -0.280495 -13.1385 0 0 0 1"/>
          <CustomFrameField Name="ProbeToTrackerTransformStatus" Value="OK"/>
          <CustomFrameField Name="ReferenceToTrackerTransform" Value="0.20935 0.912799 -0.350673 338.572 -0.272755 -0.289875 -0.917375 -68.4491 -0.93903 0.2877 0.188285 -24.6533 0 0 0 1"/>
          <CustomFrameField Name="ReferenceToTrackerTransformStatus" Value="OK"/>
          <CustomFrameField Name="StylusToTrackerTransform" Value="-0.987801 -0.110787 -0.109433 151.632 -0.0558257 -0.404098 0.91301 218.82 -0.145372 0.907982 0.392984 -134.993 0 0 0 1"/>
          <CustomFrameField Name="StylusToTrackerTransformStatus" Value="OK"/>
          <CustomFrameField Name="Timestamp" Value="2572.905343"/>
          <Segmentation SegmentationStatus="OK">
            <SegmentedPoints>
              <Point ID="0" Position="592.1 195.808 0"/>
              <Point ID="1" Position="498.569 187.81 0"/>
              <Point ID="2" Position="208.028 175.915 0"/>
              <Point ID="3" Position="584.254 324.58 0"/>
              <Point ID="4" Position="288.568 312.016 0"/>
              <Point ID="5" Position="203.753 308.829 0"/>
              <Point ID="6" Position="514.388 461.689 0"/>
              <Point ID="7" Position="438.79 456.423 0"/>
              <Point ID="8" Position="194.347 441.71 0"/>
            </SegmentedPoints>
          </Segmentation>
        </TrackedFrame>
      </Frame>
      <Frame Index="1" SegmentationStatus="OK">
        <SegmentedPoints>
          <Point WireName="7:G1_g1" Position="590.81 196.953 0"/>
          <Point WireName="8:L1_h1" Position="497.185 188.564 0"/>
          <Point WireName="9:M1_m1" Position="206.594 174.468 0"/>
          <Point WireName="4:G3_g3" Position="583.274 325.611 0"/>
          <Point WireName="5:H3_l3" Position="288.046 311.735 0"/>
          <Point WireName="6:M3_m3" Position="201.995 308.503 0"/>
          <Point WireName="1:H5_h5" Position="513.334 462.281 0"/>
          <Point WireName="2:L5_i5" Position="437.306 456.919 0"/>
          <Point WireName="3:M5_m5" Position="192.844 441.112 0"/>
        </SegmentedPoints>
        <MiddleWires>
          <MiddleWire PositionInImageFrame="497.185 188.564 0 1" PositionInProbeFrame="24.9725 8.09113 0.711149 1"/>
          <MiddleWire PositionInImageFrame="288.046 311.735 0 1" PositionInProbeFrame="34.1553 24.5173 0.950627 1"/>
          <MiddleWire PositionInImageFrame="437.306 456.919 0 1" PositionInProbeFrame="44.8505 12.8015 0.0986835 1"/>
        </MiddleWires>
        <ReprojectionError3DList>
          <ReprojectionError3D WireName="8:L1_h1" ErrorMm="0.526621"/>
          <ReprojectionError3D WireName="5:H3_l3" ErrorMm="1.31561"/>
          <ReprojectionError3D WireName="2:L5_i5" ErrorMm="0.496612"/>
        </ReprojectionError3DList>
        <ReprojectionError2DList>
          <ReprojectionError2D WireName="7:G1_g1" ErrorPx="-2.25931 2.84355"/>
          <ReprojectionError2D WireName="8:L1_h1" ErrorPx="-6.72157 -0.166965"/>
          <ReprojectionError2D WireName="9:M1_m1" ErrorPx="-12.7261 2.90609"/>
          <ReprojectionError2D WireName="4:G3_g3" ErrorPx="-2.89725 -2.99899"/>
          <ReprojectionError2D WireName="5:H3_l3" ErrorPx="-1.85377 0.998068"/>
          <ReprojectionError2D WireName="6:M3_m3" ErrorPx="-10.4267 2.43987"/>
          <ReprojectionError2D WireName="1:H5_h5" ErrorPx="-3.64644 2.92812"/>
          <ReprojectionError2D WireName="2:L5_i5" ErrorPx="-6.034 2.00909"/>
          <ReprojectionError2D WireName="3:M5_m5" ErrorPx="-12.6785 0.549277"/>
        </ReprojectionError2DList>
        <TrackedFrame Timestamp="2572.98" ImageDataValid="true" NumberOfBits="8" FrameSize="820 616">
          <CustomFrameField Name="ProbeToTrackerTransform" Value="0.214428 -0.922455 0.321088 284.39 -0.357249 0.231887 0.904766 -37.1955 -0.909062 -0.308716 -0.279823 -13.1199 0 0 0 1"/>
          <CustomFrameField Name="ProbeToTrackerTransformStatus" Value="OK"/>
          <CustomFrameField Name="ReferenceToTrackerTransform" Value="0.209872 0.912788 -0.350388 338.415 -0.271475 -0.289876 -0.917754 -68.1145 -0.939284 0.287733 0.186962 -24.7944 0 0 0 1"/>
          <CustomFrameField Name="ReferenceToTrackerTransformStatus" Value="OK"/>
          <CustomFrameField Name="StylusToTrackerTransform" Value="-0.987923 -0.109606 -0.109517 151.43 -0.0565226 -0.403172 0.913377 218.777 -0.144266 0.908537 0.392108 -135.016 0 0 0 1"/>
          <CustomFrameField Name="StylusToTrackerTransformStatus" Value="OK"/>
          <CustomFrameField Name="Timestamp" Value="2572.983529"/>
          <Segmentation SegmentationStatus="OK">
            <SegmentedPoints>
              <Point ID="0" Position="590.81 196.953 0"/>
              <Point ID="1" Position="497.185 188.564 0"/>
              <Point ID="2" Position="206.594 174.468 0"/>
              <Point ID="3" Position="583.274 325.611 0"/>
              <Point ID="4" Position="288.046 311.735 0"/>
              <Point ID="5" Position="201.995 308.503 0"/>
              <Point ID="6" Position="513.334 462.281 0"/>
              <Point ID="7" Position="437.306 456.919 0"/>
              <Point ID="8" Position="192.844 441.112 0"/>
            </SegmentedPoints>
          </Segmentation>
        </TrackedFrame>
      </Frame>
    </CalibrationData>
  </ErrorReport>
</ProbeCalibrationResult>
