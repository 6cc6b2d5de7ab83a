<?xml version="1.0"?>
<Rob TYPE="KUKA">
  <AIPos A1="-15.58" A2="41.23" A3="-96.58" A4="-81.12" A5="-11.08" A6="69.80"/>
  <Digout o1="0"/>
  <IPOC>12</IPOC>
</Rob>
