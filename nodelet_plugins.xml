<!-- One library per stage, so that each stage's heavy dependencies load only when used. -->
<class_libraries>
</class_libraries>
