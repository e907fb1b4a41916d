<?xml version="1.0"?>
<!--
  simplugin: FlightGear generic protocol for the image generator's serial link.

  Sends, once per output tick, three NMEA 0183 sentences that the simplugin add-on's Nasal
  (addon-main.nas) builds with their checksums (a generic protocol file cannot compute
  one): $PSIMW (weather), $PSIMT (time rate) and $WIMDA (pressure, temperature, humidity,
  wind). Use it next to FlightGear's own NMEA output, which carries the time (RMC).
  Install it into FG_ROOT/Protocol/ with "simplugin flightgear-protocol", which also
  prints the fgfs options; docs/flightgear.md has them all.
-->
<PropertyList>
  <generic>
    <output>
      <line_separator>newline</line_separator>
      <var_separator>newline</var_separator>
      <chunk>
        <name>weather</name>
        <type>string</type>
        <node>/sim/simplugin/psimw</node>
        <format>%s</format>
      </chunk>
      <chunk>
        <name>rate</name>
        <type>string</type>
        <node>/sim/simplugin/psimt</node>
        <format>%s</format>
      </chunk>
      <chunk>
        <name>mda</name>
        <type>string</type>
        <node>/sim/simplugin/mda</node>
        <format>%s</format>
      </chunk>
    </output>
  </generic>
</PropertyList>
