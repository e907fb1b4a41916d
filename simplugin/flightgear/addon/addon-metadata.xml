<?xml version="1.0" encoding="UTF-8"?>
<PropertyList>
  <meta>
    <file-type type="string">FlightGear add-on metadata</file-type>
    <format-version type="int">1</format-version>
  </meta>
  <addon>
    <identifier type="string">org.simplugin.link</identifier>
    <name type="string">simplugin link</name>
    <version type="string">1.0.0</version>
    <authors>
      <author>
        <name type="string">simplugin</name>
      </author>
    </authors>
    <min-FG-version type="string">2018.1.0</min-FG-version>
    <max-FG-version type="string">none</max-FG-version>
    <short-description type="string">Checksummed $PSIMW/$PSIMT/$WIMDA sentences for the simplugin image generator (protocol simplugin.xml)</short-description>
    <license>
      <designation type="string">MIT</designation>
    </license>
    <tags>
      <tag type="string">simulator</tag>
      <tag type="string">image-generator</tag>
    </tags>
  </addon>
</PropertyList>
