<PlusConfiguration version="2.1">
  <CoordinateDefinitions>
    <Transform From="Image" To="Probe" Matrix="2 0 0 -24 0 0 -1 0 0 2 0 0 0 0 0 1" Error="0" />
    <Transform From="Reference" To="Tracker" Matrix="1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1" Error="0" />
  </CoordinateDefinitions>
</PlusConfiguration>
